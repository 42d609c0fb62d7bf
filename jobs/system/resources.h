#pragma once
// Process resources for the CLI and job runner: byte-size parsing for --mem and the
// resident set size, now and at its peak. Thread-safe free functions.

#include <cstddef>
#include <string>

#include "store/base/status.h"

namespace hv {

// Parses "1048576", "512K", "64M", "1.5G", "2GiB", "300MB" (binary multiples).
Status parse_bytes(const std::string& text, size_t* out);
std::string format_bytes(size_t bytes);
// Peak resident set size of this process so far (VmHWM), in bytes; 0 if unknown.
size_t peak_rss_bytes();
// Resident set size of this process now (VmRSS), in bytes; 0 if unknown.
size_t rss_bytes();

}  // namespace hv
