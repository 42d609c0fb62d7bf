#pragma once
// ${name} variables of job files (docs/format/job.md, "Variables"). Internal to jobs/.
//
// The job text is scanned as TOML is lexed, so that a variable means the same wherever
// it stands: in a comment it is left alone; inside a basic string ("...") its value is
// escaped for that string (a quote or backslash in a --set value stays a quote or a
// backslash); inside a literal string ('...') a value that cannot be written there is
// an error; outside strings the value is inserted as it is, so a variable can stand for
// a number or an array. [vars] values may use other variables; a cycle is an error, and
// expansion is bounded in size.
#include <map>
#include <set>
#include <string>

#include "store/base/status.h"

namespace hv {

constexpr size_t kMaxExpandedJobBytes = size_t{16} << 20;

// Resolves ${...} inside the values of *vars (each value is plain text). Names a cycle
// ("a -> b -> a") or an unknown variable, with `where` (file:line:col of [vars]).
Status expand_vars(const std::string& where, std::map<std::string, std::string>* vars);

// Substitutes the (expanded) vars into `text`, TOML-aware. Unknown names are errors
// with their file:line:col; `used` gets every name referenced outside comments.
Status substitute_vars(const std::string& file, const std::string& text,
                       const std::map<std::string, std::string>& vars, std::string* out,
                       std::set<std::string>* used);

// The text of the [vars] table only, every other line blanked (line numbers kept), so
// it parses as TOML before any variable is known.
std::string vars_table_text(const std::string& text);

}  // namespace hv
