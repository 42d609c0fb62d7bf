// Texture filtering for the media inserters (ops/src/media_texture.h).
#include "ops/src/media_texture.h"

#include <algorithm>
#include <cmath>

#include "store/model/colour.h"

namespace hv {

std::vector<float> linear_pixels(const RgbImage& img) {
  std::vector<float> lin(img.rgb.size());
  for (size_t i = 0; i < lin.size(); ++i) lin[i] = srgb_to_linear(img.rgb[i]);
  return lin;
}

Eigen::Vector3f box_average(const RgbImage& img, const std::vector<float>& lin, double x0,
                            double x1, double y0, double y1) {
  auto px = [&](int x, int y) {
    x = std::clamp(x, 0, img.width - 1);
    y = std::clamp(y, 0, img.height - 1);
    const size_t i = 3 * (static_cast<size_t>(y) * img.width + x);
    return Eigen::Vector3f(lin[i], lin[i + 1], lin[i + 2]);
  };
  if (x1 - x0 < 1 || y1 - y0 < 1) {
    const double cx = 0.5 * (x0 + x1) - 0.5, cy = 0.5 * (y0 + y1) - 0.5;
    const int ix = static_cast<int>(std::floor(cx)), iy = static_cast<int>(std::floor(cy));
    const float fx = static_cast<float>(cx - ix), fy = static_cast<float>(cy - iy);
    return (1 - fy) * ((1 - fx) * px(ix, iy) + fx * px(ix + 1, iy)) +
           fy * ((1 - fx) * px(ix, iy + 1) + fx * px(ix + 1, iy + 1));
  }
  Eigen::Vector3f sum = Eigen::Vector3f::Zero();
  double wsum = 0;
  for (int y = static_cast<int>(std::floor(y0)); y < static_cast<int>(std::ceil(y1)); ++y) {
    const double wy = std::min<double>(y + 1, y1) - std::max<double>(y, y0);
    for (int x = static_cast<int>(std::floor(x0)); x < static_cast<int>(std::ceil(x1)); ++x) {
      const double w = wy * (std::min<double>(x + 1, x1) - std::max<double>(x, x0));
      sum += static_cast<float>(w) * px(x, y);
      wsum += w;
    }
  }
  return sum / static_cast<float>(wsum);
}

}  // namespace hv
