// Picking from a z-buffer (render/pick.h).
#include "render/pick.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace hv {

bool pick_depth(const Image& z, const Camera& cam, int u, int row, double radius, PickDepth mode,
                float* depth) {
  if (u < 0 || row < 0 || u >= z.width || row >= z.height) return false;
  const size_t pix = static_cast<size_t>(row) * z.width + u;
  const float z0 = z.z[pix];
  if (!(z0 > 0) || z.rgba[4 * pix + 3] < 0.5f) return false;
  const int r_px = std::max(1, static_cast<int>(std::ceil(cam.K(0, 0) * radius / z0)));
  std::vector<float> zs;
  for (int y = std::max(0, row - r_px); y <= std::min(z.height - 1, row + r_px); ++y) {
    for (int x = std::max(0, u - r_px); x <= std::min(z.width - 1, u + r_px); ++x) {
      const float v = z.z[static_cast<size_t>(y) * z.width + x];
      if (v > 0 && (x - u) * (x - u) + (y - row) * (y - row) <= r_px * r_px) zs.push_back(v);
    }
  }
  *depth = *std::min_element(zs.begin(), zs.end());
  if (mode == PickDepth::kMedian) {
    std::nth_element(zs.begin(), zs.begin() + zs.size() / 2, zs.end());
    *depth = zs[zs.size() / 2];
  }
  return true;
}

Eigen::Vector3d pick_point(const Camera& cam, int u, int row, float depth) {
  // The pixel's ray has camera z = 1, so depth z is the point z * ray + c.
  return cam.centre() + depth * cam.ray(u, cam.v_of_row(row));
}

}  // namespace hv
