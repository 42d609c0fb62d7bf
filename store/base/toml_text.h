#pragma once
// TOML text, lexed just enough to know where comments and strings are (TOML 1.0), for
// the two readers of hv's TOML files (capture manifests, job files).
//
// check_toml_text() guards toml++: Debian's toml++ 3.3 reaches an unreachable point
// (undefined behaviour in a release build) on some non-ASCII characters between tokens
// (found by hv_fuzz under UBSan, docs/reliability.md). TOML allows no non-ASCII byte
// outside strings and comments, so such a file is refused first, with its location.
#include <cstddef>
#include <string>
#include <string_view>

#include "store/base/status.h"

namespace hv {

enum class TomlContext { kValue, kComment, kBasic, kLiteral, kMlBasic, kMlLiteral };

// A file:line:column position, advanced byte by byte (a UTF-8 character counts one
// column when advanced over as one, see check_toml_text).
struct TextPos {
  int line = 1, col = 1;
  void advance(char c) {
    if (c == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
  }
  std::string at(const std::string& file) const {
    return file + ":" + std::to_string(line) + ":" + std::to_string(col);
  }
};

// The bytes at text[i] that form one lexical step (1, 2 for an escape, 3 for a
// multi-line quote), updating *in for what follows them.
size_t toml_step(std::string_view text, size_t i, TomlContext* in);

// InvalidArgument "file:line:col: ..." for a non-ASCII byte outside strings and comments,
// a byte sequence that is not UTF-8, or a NUL byte anywhere.
Status check_toml_text(const std::string& file, std::string_view text);

}  // namespace hv
