// The sRGB encoder by tables (store/model/colour.h): the same 8-bit code as the curve itself
// for every float a frame can hold, and the standard's values.
#include "store/model/colour.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

namespace hv {
namespace {

float from_bits(uint32_t b) {
  float v;
  std::memcpy(&v, &b, sizeof v);
  return v;
}

TEST(Srgb8, TheTablesGiveTheCurvesCodeAcrossZeroToOne) {
  // Every 61st float of [0, 1] (17 M of its 1.07 G), and every float within 3 ulps of
  // each level's threshold, where an off-by-one would show.
  for (uint32_t b = 0; b <= 0x3f800000u; b += 61) {
    const float v = from_bits(b);
    ASSERT_EQ(linear_to_srgb8(v), linear_to_srgb8_by_curve(v))
        << "v = " << v << " (bits " << b << ")";
  }
  for (int k = 1; k <= 255; ++k) {  // level k's threshold: the least float coded k or more
    uint32_t lo = 0, hi = 0x3f800000u;
    while (lo < hi) {
      const uint32_t mid = lo + (hi - lo) / 2;
      if (linear_to_srgb8_by_curve(from_bits(mid)) >= k)
        hi = mid;
      else
        lo = mid + 1;
    }
    for (uint32_t b = lo - 3; b <= lo + 3; ++b) {
      ASSERT_EQ(linear_to_srgb8(from_bits(b)), linear_to_srgb8_by_curve(from_bits(b)))
          << "near level " << k;
    }
  }
}

TEST(Srgb8, OutOfRangeAndSpecialValuesClampAsTheCurveDoes) {
  const float inf = std::numeric_limits<float>::infinity(),
              nan = std::numeric_limits<float>::quiet_NaN();
  for (float v :
       {-inf, -1.0f, -1e-30f, -0.0f, 0.0f, from_bits(1), 1.0f, 1.0001f, 7.5f, inf, nan, -nan}) {
    EXPECT_EQ(linear_to_srgb8(v), linear_to_srgb8_by_curve(v)) << "v = " << v;
  }
  EXPECT_EQ(linear_to_srgb8(nan), 0);
  EXPECT_EQ(linear_to_srgb8(inf), 255);
}

TEST(Srgb8, TheStandardsValues) {
  // IEC 61966-2-1: 12.92 v below 0.0031308, else 1.055 v^(1/2.4) - 0.055, times 255, rounded.
  EXPECT_EQ(linear_to_srgb8(0.0031308f), 10);  // 10.31
  EXPECT_EQ(linear_to_srgb8(0.18f), 118);      // 18 % grey: 0.4614 -> 117.65
  EXPECT_EQ(linear_to_srgb8(0.5f), 188);       // 0.7354 -> 187.52
  EXPECT_EQ(linear_to_srgb8(0.99f), 254);      // 0.9956 -> 253.87
  // And back: every 8-bit level survives a decode and an encode.
  for (int v = 0; v < 256; ++v)
    EXPECT_EQ(linear_to_srgb8(srgb_to_linear(static_cast<uint8_t>(v))), v);
}

}  // namespace
}  // namespace hv
