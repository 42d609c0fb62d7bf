// OpenImageIO's conversions of decoded pixels (store/image/decoded_reader.h).
#include "store/image/decoded_reader.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace hv::image_direct {

bool convert(const Native& src, int channels, size_t n, int nchannels, PixelType as, void* out) {
  const size_t m = n * static_cast<size_t>(nchannels);
  auto each = [&](auto sample, auto* dst) {
    for (size_t p = 0; p < n; ++p) {
      for (int c = 0; c < nchannels; ++c) dst[p * nchannels + c] = sample(p * channels + c);
    }
  };
  auto to_float = [&](float* dst) {
    if (src.type == PixelType::kUInt8)
      each([&](size_t i) { return src.u8[i] * (1.0f / 255); }, dst);
    if (src.type == PixelType::kUInt16)
      each([&](size_t i) { return src.u16[i] * (1.0f / 65535); }, dst);
    if (src.type == PixelType::kFloat) each([&](size_t i) { return src.f32[i]; }, dst);
  };
  switch (as) {
    case PixelType::kFloat:
      to_float(static_cast<float*>(out));
      return true;
    case PixelType::kUInt8: {
      auto* dst = static_cast<uint8_t*>(out);
      if (src.type == PixelType::kUInt8) each([&](size_t i) { return src.u8[i]; }, dst);
      if (src.type == PixelType::kUInt16) {
        each([&](size_t i) { return static_cast<uint8_t>((src.u16[i] * 255u + 32767u) / 65535u); },
             dst);
      }
      if (src.type == PixelType::kFloat) {
        each(
            [&](size_t i) {
              const float v = src.f32[i];
              return static_cast<uint8_t>((v > 0 ? (v < 1 ? v : 1.0f) : 0.0f) * 255 + 0.5f);
            },
            dst);
      }
      return true;
    }
    case PixelType::kUInt16: {
      auto* dst = static_cast<uint16_t*>(out);
      if (src.type == PixelType::kUInt8)
        each([&](size_t i) { return static_cast<uint16_t>(src.u8[i] * 257u); }, dst);
      if (src.type == PixelType::kUInt16) each([&](size_t i) { return src.u16[i]; }, dst);
      if (src.type == PixelType::kFloat) {
        each(
            [&](size_t i) {
              const float v = src.f32[i];
              return static_cast<uint16_t>((v > 0 ? (v < 1 ? v : 1.0f) : 0.0f) * 65535 + 0.5f);
            },
            dst);
      }
      return true;
    }
    case PixelType::kUInt32: {
      if (src.type == PixelType::kFloat) return false;
      std::vector<float> f(m);
      to_float(f.data());
      auto* dst = static_cast<uint32_t*>(out);
      for (size_t i = 0; i < m; ++i)
        dst[i] = static_cast<uint32_t>(static_cast<double>(f[i]) * 4294967295.0 + 0.5);
      return true;
    }
    default:
      return false;
  }
}

}  // namespace hv::image_direct
