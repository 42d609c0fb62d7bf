// The nearest-point forward warp (render/point_warp.h).
#include "render/point_warp.h"

#include <cmath>

namespace hv {

void forward_warp(const std::vector<SliceSample>& samples, const Camera& cam, PointWarp* out) {
  const size_t n = static_cast<size_t>(cam.width) * cam.height;
  out->width = cam.width;
  out->height = cam.height;
  out->rgb.assign(3 * n, 0);
  out->hit.assign(n, 0);
  out->z.assign(n, INFINITY);
  for (const SliceSample& p : samples) {
    double u, v, d;
    if (!cam.project(Eigen::Vector3d(p.position[0], p.position[1], p.position[2]), &u, &v, &d))
      continue;
    const long col = std::lround(u), row = std::lround(cam.row_of_v(v));
    if (col < 0 || col >= cam.width || row < 0 || row >= cam.height) continue;
    const size_t i = static_cast<size_t>(row) * cam.width + col;
    if (d < out->z[i]) {
      out->z[i] = static_cast<float>(d);
      out->hit[i] = 1;
      for (int c = 0; c < 3; ++c) out->rgb[3 * i + c] = p.colour[c];
    }
  }
}

}  // namespace hv
