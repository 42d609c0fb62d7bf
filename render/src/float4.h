#pragma once
// Four floats as one value (GCC/Clang vector extensions: SSE2 on x86-64, NEON on arm64),
// for the splatter's per-pixel loops, and an exp() built only of +, -, * and bit shifts,
// so that its value is the same in every lane and on every machine (the file using it is
// compiled with -ffp-contract=off).

#include <cstdint>
#include <cstring>

namespace hv {

typedef float float4 __attribute__((vector_size(16)));
typedef int32_t int4 __attribute__((vector_size(16)));  // comparisons give 0 or -1 per lane

inline float4 splat4(float x) { return float4{x, x, x, x}; }

inline float4 load4(const float* p) {
  float4 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void store4(float* p, float4 v) { std::memcpy(p, &v, sizeof v); }
inline int4 load4(const uint32_t* p) {
  int4 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void store4(uint32_t* p, int4 v) { std::memcpy(p, &v, sizeof v); }

inline float4 select4(int4 mask, float4 yes, float4 no) {
  // A cast between vector types of one size keeps the bits (GCC, Clang).
  return (float4)(((int4)yes & mask) | ((int4)no & ~mask));
}
// True if any lane of a comparison's mask is set (one movmskps on x86-64).
inline bool any4(int4 mask) {
#ifdef __SSE2__
  return __builtin_ia32_movmskps((float4)mask) != 0;
#else
  return (mask[0] | mask[1] | mask[2] | mask[3]) != 0;
#endif
}

inline float4 min4(float4 a, float4 b) { return select4(b < a, b, a); }
inline float4 max4(float4 a, float4 b) { return select4(a < b, b, a); }

// e^x for x <= 0, to about 2e-7 relative (clamped below at -80, e^-80 ~ 1.8e-35):
// e^x = 2^n 2^f with n = round(x log2 e) and |f| <= 1/2, 2^f = e^g (g = f ln 2, |g| <= 0.35)
// by its Taylor series to g^6 (remainder < 1.2e-7).
inline float4 exp4_nonpositive(float4 x) {
  x = max4(x, splat4(-80.0f));
  const float4 y = x * 1.44269504088896341f;  // log2 e
  const float4 magic = splat4(12582912.0f);   // 1.5 2^23: adding it rounds to an integer
  const float4 k = (y + magic) - magic;
  const float4 g = (y - k) * 0.693147180559945309f;
  float4 p = 1.0f + g * (1.0f / 6.0f);
  p = 1.0f + g * (1.0f / 5.0f) * p;
  p = 1.0f + g * (1.0f / 4.0f) * p;
  p = 1.0f + g * (1.0f / 3.0f) * p;
  p = 1.0f + g * (1.0f / 2.0f) * p;
  p = 1.0f + g * p;
  const int4 n = __builtin_convertvector(k, int4);
  // Times 2^n in the exponent bits: p is in [0.7, 1.42], n >= -116, so the result stays normal.
  return (float4)((int4)p + (n << 23));
}

}  // namespace hv
