#pragma once
// Libraries' messages (OIIO, OCIO, OpenEXR) may span lines; hv's errors are one line each.
#include <string>

namespace hv {

inline std::string one_line(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  for (size_t p = s.find('\n'); p != std::string::npos; p = s.find('\n', p)) s.replace(p, 1, "; ");
  return s;
}

}  // namespace hv
