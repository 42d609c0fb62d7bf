#pragma once
// JSON text of string fields, made by the JSON library (never by concatenation), for the
// records and notes whose fields are user text: a selection, clipboard or store name may
// hold any character ("\, newlines, non-ASCII) and still reads back exactly. Bytes that
// are not UTF-8 are replaced by U+FFFD rather than throwing.
#include <string>
#include <utility>
#include <vector>

namespace hv {

// {"k1":"v1","k2":"v2",...}, keys in the order given.
std::string json_text(const std::vector<std::pair<std::string, std::string>>& fields);

// The text of one JSON string value, quotes included: "a\"b".
std::string json_quoted(const std::string& value);

}  // namespace hv
