// sRGB transfer curve (store/colour.h).
#include "store/colour.h"

#include <array>
#include <cmath>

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

float srgb_decode(float s) { return s <= 0.04045f ? s / 12.92f : std::pow((s + 0.055f) / 1.055f, 2.4f); }

float srgb_to_linear(uint8_t v) { return decoded()[v]; }

const float* srgb_to_linear_table() { return decoded().data(); }

uint8_t linear_to_srgb8(float v) {
  v = std::fmin(std::fmax(v, 0.0f), 1.0f);
  const float s = v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1.0f / 2.4f) - 0.055f;
  return static_cast<uint8_t>(std::lround(s * 255.0f));
}

}  // namespace hv
