#pragma once
// Little-endian fixed-width integer coding for the on-disk formats (docs/format/store.md),
// the bits of floats, and the zigzag map that makes small signed deltas small unsigned
// numbers.
#include <cstdint>
#include <cstring>
#include <string>

namespace hv {

inline void encode_fixed32(char* dst, uint32_t v) {
  for (int i = 0; i < 4; ++i) dst[i] = static_cast<char>((v >> (8 * i)) & 0xff);
}
inline uint32_t decode_fixed32(const char* p) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<uint32_t>(static_cast<uint8_t>(p[i])) << (8 * i);
  return v;
}
inline uint16_t decode_fixed16(const char* p) {
  return static_cast<uint16_t>(static_cast<uint8_t>(p[0]) | (static_cast<uint8_t>(p[1]) << 8));
}
inline void put_fixed32(std::string* dst, uint32_t v) {
  char b[4];
  encode_fixed32(b, v);
  dst->append(b, 4);
}
inline uint64_t decode_fixed64(const char* p) {
  return decode_fixed32(p) | static_cast<uint64_t>(decode_fixed32(p + 4)) << 32;
}
inline void put_fixed64(std::string* dst, uint64_t v) {
  put_fixed32(dst, static_cast<uint32_t>(v));
  put_fixed32(dst, static_cast<uint32_t>(v >> 32));
}
inline void put_fixed16(std::string* dst, uint16_t v) {
  dst->push_back(static_cast<char>(v & 0xff));
  dst->push_back(static_cast<char>(v >> 8));
}

// The same bits as another type of the same size (std::bit_cast, C++20).
template <class To, class From>
To same_bits(From v) {
  static_assert(sizeof(To) == sizeof(From), "same size");
  To out;
  std::memcpy(&out, &v, sizeof out);
  return out;
}
inline uint32_t float_bits(float f) { return same_bits<uint32_t>(f); }
inline float bits_float(uint32_t u) { return same_bits<float>(u); }

// Zigzag: 0, -1, 1, -2, ... -> 0, 1, 2, 3, ... (a delta taken modulo 2^32 or 2^64).
inline uint32_t zigzag32(uint32_t d) {
  return (d << 1) ^ static_cast<uint32_t>(static_cast<int32_t>(d) >> 31);
}
inline uint32_t unzigzag32(uint32_t z) { return (z >> 1) ^ (~(z & 1) + 1); }
inline uint64_t zigzag64(uint64_t d) {
  return (d << 1) ^ static_cast<uint64_t>(static_cast<int64_t>(d) >> 63);
}
inline uint64_t unzigzag64(uint64_t z) { return (z >> 1) ^ (~(z & 1) + 1); }

}  // namespace hv
