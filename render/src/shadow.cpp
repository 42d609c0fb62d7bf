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
  const Eigen::Vector3d helper =
      std::abs(z.y()) < 0.9 ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitX();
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

// The depth of the nearest surface a pixel shows, from its front layer's depth `z` and
// the nearest core's `zn` (0: none). At a silhouette the front layer's blended depth lies
// between the surfaces, so the core's is nearer; where a magnified surface's cores leave
// gaps its outer footprints still form the front layer, and a core seen through a gap is
// farther than the layer's depth: that surface is not the one the pixel shows.
float nearest_surface(float z, float zn) {
  if (!(zn > 0)) return z;
  if (!(z > 0)) return zn;
  return std::min(z, zn);
}

}  // namespace

size_t shadow_work_bytes(const ShadowOptions& o, ShadowLight::Kind kind) {
  const size_t faces = kind == ShadowLight::Kind::kPoint ? 6 : 1;
  const size_t texels = static_cast<size_t>(o.map_size) * o.map_size;
  return texels * (sizeof(float) * 6 + sizeof(uint32_t)) +
         faces * texels * sizeof(float);  // one render, the depths
}

void apply_shadows(const std::vector<SliceSample>& samples, const Camera& cam,
                   const ShadowLight& light, const ShadowOptions& o, const SplatOptions& so,
                   Image* view) {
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
    faces.push_back(light_camera(light.position, light.direction,
                                 0.5 * (o.map_size - 1) / std::tan(half), o.map_size));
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
  // The map's depth is its front layer's: splats within depth_tolerance of the nearest,
  // a share of the depth. A directional light's camera stands 100 scene radii away, so
  // that share would be 100 times the scene's size there and the front layer would take
  // in the far side of every caster (a sphere's average depth lies inside it: the lit half
  // shadowed itself). Its tolerance is the same share of the scene's radius instead.
  if (light.kind == ShadowLight::Kind::kDirectional) ls.depth_tolerance = so.depth_tolerance / 100;
  ls.boundary_alpha = 1;
  ls.keep_nearest_depth = true;
  ls.draw_selection = 0;
  // Only each map's depth is kept: one full render at a time, then 4 bytes a texel.
  std::vector<std::vector<float>> maps(faces.size());
  for (size_t f = 0; f < faces.size(); ++f) {
    Image map;
    splat_render(casters, faces[f], ls, &map, nullptr);
    // A caster covers a texel where its splats' coverage reaches one half: their Gaussian
    // tails beyond its edge would otherwise grow every shadow by a splat radius.
    for (size_t i = 0; i < map.z.size(); ++i) {
      map.z[i] = map.rgba[4 * i + 3] < 0.5f ? 0 : nearest_surface(map.z[i], map.z_nearest[i]);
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
  // The depth the view shows at a pixel (0: nothing), and the point it is in the scene.
  auto depth_at = [&](int x, int y) -> float {
    if (x < 0 || y < 0 || x >= view->width || y >= view->height) return 0;
    const size_t i = static_cast<size_t>(y) * view->width + x;
    return nearest_surface(view->z[i],
                           view->z_nearest.size() == pixels ? view->z_nearest[i] : 0.0f);
  };
  auto point_at = [&](int x, int y, float z) {
    return Eigen::Vector3d(cam.R.transpose() *
                           (z * (Kinv * Eigen::Vector3d(x, cam.v_of_row(y), 1.0)) - cam.t));
  };
  // A point in a light face's texels and depth: (u, v, z).
  auto in_light = [](const Camera& lc, const Eigen::Vector3d& X) {
    const Eigen::Vector3d q = lc.R * X + lc.t;
    return Eigen::Vector3d(lc.K(0, 0) * q.x() / q.z() + lc.K(0, 2),
                           lc.K(1, 1) * q.y() / q.z() + lc.K(1, 2), q.z());
  };
  for (int y = 0; y < view->height; ++y) {
    for (int x = 0; x < view->width; ++x) {
      const size_t i = static_cast<size_t>(y) * view->width + x;
      const float z = depth_at(x, y);
      if (!(z > 0)) continue;
      // The surface the pixel shows, back in the scene (as the splatter projected it).
      const Eigen::Vector3d X = point_at(x, y, z);
      const size_t face = face_of(X);
      const Camera& lc = faces[face];
      const std::vector<float>& map = maps[face];
      const Eigen::Vector3d lq = lc.R * X + lc.t;
      if (lq.z() <= 0) continue;
      const Eigen::Vector3d L = in_light(lc, X);
      const double lu = L.x(), lv = L.y();
      // Slope-scaled bias: a map texel holds its splats' depth over the texel's width, so a
      // surface slanted to the light differs from the map by its slope across a texel or
      // two, and would shadow itself (acne). The slope is the receiver's: its light depth's
      // change per texel along u and v, from the view's neighbouring pixels on the same
      // surface (on each axis the one nearer in depth; none across a depth edge).
      double slope = 0;
      {
        Eigen::Vector3d d[2];
        bool ok = true;
        for (int axis = 0; axis < 2 && ok; ++axis) {
          double best = 0;
          bool found = false;
          for (int sgn : {1, -1}) {
            const int nx = x + (axis == 0 ? sgn : 0), ny = y + (axis == 1 ? sgn : 0);
            const float zn = depth_at(nx, ny);
            if (!(zn > 0) || std::abs(zn - z) > 0.05f * z) continue;  // another surface
            if (found && std::abs(zn - z) >= best) continue;
            const Eigen::Vector3d Xn = point_at(nx, ny, zn);
            if (!((lc.R * Xn + lc.t).z() > 0)) continue;
            d[axis] = (in_light(lc, Xn) - L) * sgn;
            best = std::abs(zn - z);
            found = true;
          }
          ok = found;
        }
        if (ok) {
          // [du dv] per view pixel along x and y, solved for the depth's change per texel.
          const double a = d[0].x(), b = d[0].y(), c = d[1].x(), e = d[1].y();
          const double det = a * e - b * c;
          if (std::abs(det) > 1e-9) {
            const double dzdu = (d[0].z() * e - d[1].z() * b) / det,
                         dzdv = (a * d[1].z() - c * d[0].z()) / det;
            // The view's depth is its splats' over a pixel too: the light depth's change
            // across one view pixel counts as well. Edge-on to the light (a silhouette, a
            // terminator) the slope is unbounded: held to ten times the fixed bias.
            const double per_px = std::abs(d[0].z()) + std::abs(d[1].z());
            if (std::isfinite(dzdu) && std::isfinite(dzdv)) {
              slope = std::min(std::abs(dzdu) + std::abs(dzdv) + per_px, 10 * o.bias);
            }
          }
        }
      }
      const int tu = static_cast<int>(std::lround(lu)), tv = static_cast<int>(std::lround(lv));
      int dark = 0;
      for (int dy = -n; dy <= n; ++dy) {
        for (int dx = -n; dx <= n; ++dx) {
          const int u = tu + dx, v = tv + dy;
          if (u < 0 || v < 0 || u >= lc.width || v >= lc.height) continue;
          const float mz = map[static_cast<size_t>(v) * lc.width + u];
          dark += mz > 0 && lq.z() - mz > o.bias + slope;  // Williams [26], slope-scaled
        }
      }
      if (dark == 0) continue;
      const float k = static_cast<float>(light.strength * dark / taps);
      view->shadow[i] = k;
      for (int c = 0; c < 3; ++c)
        view->rgba[4 * i + c] *= 1.0f - k * static_cast<float>(light.colour[c]);
    }
  }
}

}  // namespace hv
