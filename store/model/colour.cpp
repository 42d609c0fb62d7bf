// sRGB transfer curve (store/model/colour.h).
#include "store/model/colour.h"

#include <array>
#include <cmath>
#include <cstring>
#include <limits>

namespace hv {
namespace {

float decode(uint8_t v) { return srgb_decode(v / 255.0f); }

// The 256 levels decoded once: the same floats as decode(), without a pow per call (the
// splatter converted every sample's colour through it).
const std::array<float, 256>& decoded() {
  static const std::array<float, 256> table = [] {
    std::array<float, 256> t{};
    for (int v = 0; v < 256; ++v) t[v] = decode(static_cast<uint8_t>(v));
    return t;
  }();
  return table;
}

}  // namespace

float srgb_decode(float s) {
  return s <= 0.04045f ? s / 12.92f : std::pow((s + 0.055f) / 1.055f, 2.4f);
}

float srgb_to_linear(uint8_t v) { return decoded()[v]; }

const float* srgb_to_linear_table() { return decoded().data(); }

uint8_t linear_to_srgb8_by_curve(float v) {
  v = std::fmin(std::fmax(v, 0.0f), 1.0f);
  const float s = v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1.0f / 2.4f) - 0.055f;
  return static_cast<uint8_t>(std::lround(s * 255.0f));
}

namespace {

// linear_to_srgb8_by_curve without a pow a call (three a pixel of every 8-bit frame a
// render writes): the curve's code is non-decreasing in v (checked over every float of
// [0, 1]), so it is the number of levels k >= 1 whose least v, `least[k]`, is at most v.
// A bucket of floats sharing their top 16 bits starts the count at its first float's code
// (`start`); none spans more than one level, so one step finishes it. The tables are made
// from the curve itself: the same code for every float.
struct Srgb8Table {
  std::array<float, 257>
      least;  // least[k]: the smallest float in [0, 1] coded k or more; least[256] = +inf
  std::array<uint8_t, (0x3f800000u >> 16) + 1> start;
};

float from_bits(uint32_t b) {
  float v;
  std::memcpy(&v, &b, sizeof v);
  return v;
}

const Srgb8Table& srgb8_table() {
  static const Srgb8Table table = [] {
    Srgb8Table t{};
    t.least[0] = 0.0f;
    for (int k = 1; k <= 255; ++k) {
      uint32_t lo = 0, hi = 0x3f800000u;  // the code of 1.0f is 255 >= k
      while (lo < hi) {
        const uint32_t mid = lo + (hi - lo) / 2;
        if (linear_to_srgb8_by_curve(from_bits(mid)) >= k)
          hi = mid;
        else
          lo = mid + 1;
      }
      t.least[k] = from_bits(lo);
    }
    t.least[256] = std::numeric_limits<float>::infinity();
    for (uint32_t i = 0; i < t.start.size(); ++i)
      t.start[i] = linear_to_srgb8_by_curve(from_bits(i << 16));
    return t;
  }();
  return table;
}

}  // namespace

uint8_t linear_to_srgb8(float v) {
  if (!(v > 0.0f)) return 0;  // NaN too, as the curve's clamp makes it
  if (v >= 1.0f) return 255;
  uint32_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  const Srgb8Table& t = srgb8_table();
  unsigned k = t.start[bits >> 16];
  k += v >= t.least[k + 1];         // without a branch: a bucket spans at most one level
  while (v >= t.least[k + 1]) ++k;  // (so this is never taken; exact whatever pow is)
  return static_cast<uint8_t>(k);
}

}  // namespace hv
