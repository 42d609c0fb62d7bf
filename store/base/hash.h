#pragma once
// FNV-1a, 64-bit: hv's one non-cryptographic hash (run ids, capture fingerprints, cache keys
// of block lists, ids of samples of stores older than format 6). Stable across builds and
// machines: what it names is written to disk. Its offset basis is 1469598103934665603, the
// published one (14695981039346656037) less its last digit, as hv has always computed it;
// it stays so, since fingerprints in stores and journal names depend on it (the test pins
// the values).

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

namespace hv {

class Fnv1a {
 public:
  Fnv1a& bytes(const void* p, size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (size_t i = 0; i < n; ++i) h_ = (h_ ^ b[i]) * kPrime;
    return *this;
  }
  Fnv1a& text(std::string_view s) { return bytes(s.data(), s.size()); }
  // The eight bytes of `x`, least significant first (the same on every host).
  Fnv1a& u64(uint64_t x) {
    for (int i = 0; i < 8; ++i) h_ = (h_ ^ ((x >> (8 * i)) & 0xff)) * kPrime;
    return *this;
  }
  uint64_t value() const { return h_; }
  // Sixteen lower-case hex digits.
  std::string hex() const {
    char b[24];
    std::snprintf(b, sizeof(b), "%016llx", static_cast<unsigned long long>(h_));
    return b;
  }

 private:
  static constexpr uint64_t kPrime = 1099511628211ull;
  uint64_t h_ = 1469598103934665603ull;
};

inline std::string fnv1a_hex(std::string_view s) { return Fnv1a().text(s).hex(); }

}  // namespace hv
