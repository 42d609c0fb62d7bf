// Where TOML's comments and strings are (store/base/toml_text.h).
#include "store/base/toml_text.h"

namespace hv {

size_t toml_step(std::string_view text, size_t i, TomlContext* in) {
  using C = TomlContext;
  const char c = text[i];
  auto at = [&](const char* s) { return text.compare(i, 3, s) == 0; };
  switch (*in) {
    case C::kValue:
      if (c == '#') {
        *in = C::kComment;
      } else if (at("\"\"\"")) {
        *in = C::kMlBasic;
        return 3;
      } else if (at("'''")) {
        *in = C::kMlLiteral;
        return 3;
      } else if (c == '"') {
        *in = C::kBasic;
      } else if (c == '\'') {
        *in = C::kLiteral;
      }
      return 1;
    case C::kComment:
      if (c == '\n') *in = C::kValue;
      return 1;
    case C::kBasic:
      if (c == '\\' && i + 1 < text.size() && text[i + 1] != '\n') return 2;
      if (c == '"' || c == '\n') *in = C::kValue;
      return 1;
    case C::kLiteral:
      if (c == '\'' || c == '\n') *in = C::kValue;
      return 1;
    case C::kMlBasic:
      if (c == '\\') return 2;
      if (at("\"\"\"")) {
        *in = C::kValue;
        return 3;
      }
      return 1;
    case C::kMlLiteral:
      if (at("'''")) {
        *in = C::kValue;
        return 3;
      }
      return 1;
  }
  return 1;
}

namespace {

// Length of the well-formed UTF-8 sequence at text[i] (Unicode 15, Table 3-7), or 0.
size_t utf8_length(std::string_view text, size_t i) {
  const unsigned char c = static_cast<unsigned char>(text[i]);
  size_t n = 0;
  unsigned char lo = 0x80, hi = 0xbf;  // the second byte's range
  if (c >= 0xc2 && c <= 0xdf) {
    n = 2;
  } else if (c >= 0xe0 && c <= 0xef) {
    n = 3;
    if (c == 0xe0) lo = 0xa0;
    if (c == 0xed) hi = 0x9f;  // no surrogates
  } else if (c >= 0xf0 && c <= 0xf4) {
    n = 4;
    if (c == 0xf0) lo = 0x90;
    if (c == 0xf4) hi = 0x8f;
  } else {
    return 0;
  }
  if (i + n > text.size()) return 0;
  for (size_t k = 1; k < n; ++k) {
    const unsigned char b = static_cast<unsigned char>(text[i + k]);
    if (b < (k == 1 ? lo : 0x80) || b > (k == 1 ? hi : 0xbf)) return 0;
  }
  return n;
}

}  // namespace

Status check_toml_text(const std::string& file, std::string_view text) {
  TomlContext in = TomlContext::kValue;
  TextPos pos;
  for (size_t i = 0; i < text.size();) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    const std::string where = pos.at(file);
    if (c == 0) return Status::invalid_argument(where + ": a NUL byte (not a text file?)");
    if (c >= 0x80 && in == TomlContext::kValue) {
      return Status::invalid_argument(where +
                                      ": a non-ASCII character outside a string or comment "
                                      "(TOML keys and values may hold one only inside quotes)");
    }
    if (c >= 0x80) {  // one whole character, inside a string or a comment
      const size_t len = utf8_length(text, i);
      if (len == 0)
        return Status::invalid_argument(where +
                                        ": not valid UTF-8 (a TOML file must be UTF-8 text)");
      i += len;
      ++pos.col;
      continue;
    }
    const size_t n = toml_step(text, i, &in);
    for (size_t k = 0; k < n && i < text.size(); ++k, ++i) pos.advance(text[i]);
  }
  return Status::ok();
}

}  // namespace hv
