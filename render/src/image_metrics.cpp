// Picture-quality figures (render/image_metrics.h).
#include "render/image_metrics.h"

#include <algorithm>
#include <cmath>

namespace hv {

std::vector<uint8_t> to_srgb8_rgb(const Image& img) {
  std::vector<uint8_t> out(3 * static_cast<size_t>(img.width) * img.height);
  for (size_t i = 0; i < out.size() / 3; ++i) {
    for (int c = 0; c < 3; ++c) out[3 * i + c] = img.srgb8(i, c);
  }
  return out;
}

double psnr_rgb8(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b,
                 const std::vector<uint8_t>& mask) {
  double se = 0;
  size_t n = 0;
  for (size_t i = 0; i < mask.size(); ++i) {
    if (!mask[i]) continue;
    for (int c = 0; c < 3; ++c) {
      const double d = double(a[3 * i + c]) - b[3 * i + c];
      se += d * d;
    }
    n += 3;
  }
  if (n == 0) return 0;
  return se == 0 ? 99.0 : 10 * std::log10(255.0 * 255.0 / (se / n));
}

double masked_ssim(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b,
                   const std::vector<uint8_t>& mask, int width, int height) {
  const size_t n = static_cast<size_t>(width) * height;
  std::vector<float> ya(n), yb(n);
  for (size_t i = 0; i < n; ++i) {
    ya[i] = 0.299f * a[3 * i] + 0.587f * a[3 * i + 1] + 0.114f * a[3 * i + 2];
    yb[i] = 0.299f * b[3 * i] + 0.587f * b[3 * i + 1] + 0.114f * b[3 * i + 2];
  }
  constexpr int kR = 5;
  float g[2 * kR + 1];
  for (int k = -kR; k <= kR; ++k) g[k + kR] = std::exp(-k * k / (2 * 1.5f * 1.5f));
  const double c1 = std::pow(0.01 * 255, 2), c2 = std::pow(0.03 * 255, 2);
  double sum = 0;
  size_t count = 0;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      if (!mask[static_cast<size_t>(y) * width + x]) continue;
      double w = 0, ma = 0, mb = 0, saa = 0, sbb = 0, sab = 0;
      for (int dy = -kR; dy <= kR; ++dy) {
        const int yy = y + dy;
        if (yy < 0 || yy >= height) continue;
        for (int dx = -kR; dx <= kR; ++dx) {
          const int xx = x + dx;
          if (xx < 0 || xx >= width) continue;
          const size_t j = static_cast<size_t>(yy) * width + xx;
          if (!mask[j]) continue;
          const double wj = g[dy + kR] * g[dx + kR];
          w += wj;
          ma += wj * ya[j];
          mb += wj * yb[j];
          saa += wj * ya[j] * ya[j];
          sbb += wj * yb[j] * yb[j];
          sab += wj * ya[j] * yb[j];
        }
      }
      ma /= w;
      mb /= w;
      const double va = std::max(0.0, saa / w - ma * ma), vb = std::max(0.0, sbb / w - mb * mb);
      const double cov = sab / w - ma * mb;
      sum += (2 * ma * mb + c1) * (2 * cov + c2) / ((ma * ma + mb * mb + c1) * (va + vb + c2));
      ++count;
    }
  }
  return count ? sum / count : 0;
}

}  // namespace hv
