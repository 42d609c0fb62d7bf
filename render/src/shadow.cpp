// Shadow mapping (render/shadow.h).
#include "render/shadow.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>

namespace hv {
namespace {

// A pinhole camera at `eye` looking along `dir`, `size` x `size` texels, focal length f.
Camera light_camera(const Eigen::Vector3d& eye, const Eigen::Vector3d& dir, double f, int size) {
  const Eigen::Vector3d z = dir.normalized();
  const Eigen::Vector3d helper = std::abs(z.y()) < 0.9 ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitX();
  const Eigen::Vector3d x = helper.cross(z).normalized();  // camera x right, y down, z forward
  const Eigen::Vector3d y = z.cross(x);
  Camera c;
  c.name = "light";
  c.width = c.height = size;
  c.R.row(0) = x;
  c.R.row(1) = y;
  c.R.row(2) = z;
  c.t = -c.R * eye;
  c.K << f, 0, 0.5 * (size - 1), 0, f, 0.5 * (size - 1), 0, 0, 1;
  return c;
}

}  // namespace

size_t shadow_work_bytes(const ShadowOptions& o, ShadowLight::Kind kind) {
  const size_t faces = kind == ShadowLight::Kind::kPoint ? 6 : 1;
  const size_t texels = static_cast<size_t>(o.map_size) * o.map_size;
  return texels * (sizeof(float) * 6 + sizeof(uint32_t)) + faces * texels * sizeof(float);  // one render, the depths
}

void apply_shadows(const std::vector<SliceSample>& samples, const Camera& cam, const ShadowLight& light,
                   const ShadowOptions& o, const SplatOptions& so, Image* view) {
  std::vector<SliceSample> casters;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e30), hi = -lo;
  for (const SliceSample& s : samples) {
    if (!so.draws(s)) continue;  // a cutout's evidence
    const Eigen::Vector3d p(s.position[0], s.position[1], s.position[2]);
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
    if (o.all_cast || s.object != 0) casters.push_back(s);
  }
  const size_t pixels = static_cast<size_t>(view->width) * view->height;
  view->shadow.assign(pixels, 0.0f);
  if (casters.empty()) return;
  // The light's views: far away and narrow for a directional light (nearly parallel
  // rays over the scene's bounding sphere), the cone itself for a spot, and the six
  // 90-degree faces of a cube map around a point light.
  std::vector<Camera> faces;
  if (light.kind == ShadowLight::Kind::kDirectional) {
    const Eigen::Vector3d centre = 0.5 * (lo + hi);
    const double r = std::max(0.5 * (hi - lo).norm(), 1e-6);
    const double dist = 100 * r;
    faces.push_back(light_camera(centre - dist * light.direction.normalized(), light.direction,
                                 0.5 * (o.map_size - 1) * dist / r, o.map_size));
  } else if (light.kind == ShadowLight::Kind::kSpot) {
    const double half = std::clamp(light.spot_angle_deg, 1.0, 85.0) * M_PI / 180;
    faces.push_back(light_camera(light.position, light.direction, 0.5 * (o.map_size - 1) / std::tan(half), o.map_size));
  } else {
    for (int axis = 0; axis < 3; ++axis) {
      for (double sign : {1.0, -1.0}) {
        Eigen::Vector3d d = Eigen::Vector3d::Zero();
        d[axis] = sign;
        faces.push_back(light_camera(light.position, d, 0.5 * (o.map_size - 1), o.map_size));
      }
    }
  }
  SplatOptions ls = so;
  ls.camera_centres.clear();  // depth only: no view weighting
  ls.boundary_alpha = 1;
  ls.keep_nearest_depth = false;
  ls.draw_selection = 0;
  // Only each map's depth is kept: one full render at a time, then 4 bytes a texel.
  std::vector<std::vector<float>> maps(faces.size());
  for (size_t f = 0; f < faces.size(); ++f) {
    Image map;
    splat_render(casters, faces[f], ls, &map, nullptr);
    // A caster covers a texel where its splats' coverage reaches one half: their Gaussian
    // tails beyond its edge would otherwise grow every shadow by a splat radius.
    for (size_t i = 0; i < map.z.size(); ++i) {
      if (map.rgba[4 * i + 3] < 0.5f) map.z[i] = 0;
    }
    maps[f] = std::move(map.z);
  }
  // The face a point looks up: the cube face of its direction from the light (else the one).
  auto face_of = [&](const Eigen::Vector3d& X) -> size_t {
    if (faces.size() == 1) return 0;
    Eigen::Index axis = 0;
    const Eigen::Vector3d d = X - light.position;
    d.cwiseAbs().maxCoeff(&axis);
    return static_cast<size_t>(2 * axis + (d[axis] < 0 ? 1 : 0));
  };
  const Eigen::Matrix3d Kinv = cam.K.inverse();
  const int n = o.pcf_radius;
  const int taps = (2 * n + 1) * (2 * n + 1);
  for (int y = 0; y < view->height; ++y) {
    for (int x = 0; x < view->width; ++x) {
      const size_t i = static_cast<size_t>(y) * view->width + x;
      const float z = view->z_nearest.size() == pixels && view->z_nearest[i] > 0 ? view->z_nearest[i] : view->z[i];
      if (!(z > 0)) continue;
      // The surface the pixel shows, back in the scene (as the splatter projected it).
      const Eigen::Vector3d X = cam.R.transpose() * (z * (Kinv * Eigen::Vector3d(x, cam.v_of_row(y), 1.0)) - cam.t);
      const size_t face = face_of(X);
      const Camera& lc = faces[face];
      const std::vector<float>& map = maps[face];
      const Eigen::Vector3d lq = lc.R * X + lc.t;
      if (lq.z() <= 0) continue;
      const double lu = lc.K(0, 0) * lq.x() / lq.z() + lc.K(0, 2), lv = lc.K(1, 1) * lq.y() / lq.z() + lc.K(1, 2);
      const int tu = static_cast<int>(std::lround(lu)), tv = static_cast<int>(std::lround(lv));
      int dark = 0;
      for (int dy = -n; dy <= n; ++dy) {
        for (int dx = -n; dx <= n; ++dx) {
          const int u = tu + dx, v = tv + dy;
          if (u < 0 || v < 0 || u >= lc.width || v >= lc.height) continue;
          const float mz = map[static_cast<size_t>(v) * lc.width + u];
          dark += mz > 0 && lq.z() - mz > o.bias;
        }
      }
      if (dark == 0) continue;
      const float k = static_cast<float>(light.strength * dark / taps);
      view->shadow[i] = k;
      for (int c = 0; c < 3; ++c) view->rgba[4 * i + c] *= 1.0f - k * static_cast<float>(light.colour[c]);
    }
  }
}

}  // namespace hv
