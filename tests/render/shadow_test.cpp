// No shadow acne (issue 41): a caster lit from its front shadows no pixel of its own
// surface beyond a one-pixel rim: a quad lit at 0, 45, 60 and 75 degrees from its normal
// and seen from the front or from the side, and a sphere, whose lit half (n . l > 0.2)
// stays lit, at shadow map sizes 512 to 4096. The cast shadows of the compositing tests
// (tests/cli/composite_test.cpp) still hold.
#include "render/shadow.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <functional>

#include "render/camera_path.h"
#include "render/splat.h"

namespace hv {
namespace {

// A sample at p with tangents a, b (its Eq. 3 footprint), of an inserted object.
SliceSample sample(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  SliceSample s{};
  for (int k = 0; k < 3; ++k) s.position[k] = static_cast<float>(p[k]);
  const Eigen::Matrix3d V = a * a.transpose() + b * b.transpose();
  s.cov[0] = static_cast<float>(V(0, 0));
  s.cov[1] = static_cast<float>(V(0, 1));
  s.cov[2] = static_cast<float>(V(0, 2));
  s.cov[3] = static_cast<float>(V(1, 1));
  s.cov[4] = static_cast<float>(V(1, 2));
  s.cov[5] = static_cast<float>(V(2, 2));
  const Eigen::Vector3d n = a.cross(b).normalized();
  for (int k = 0; k < 3; ++k) s.normal[k] = static_cast<float>(n[k]);
  s.colour[0] = s.colour[1] = s.colour[2] = 200;
  s.object = 1;  // inserted: it casts
  s.label = 1;
  return s;
}

// A 1 m square in the plane z = 0 facing +z, one sample every `step` metres.
std::vector<SliceSample> quad(double step) {
  std::vector<SliceSample> out;
  const int n = static_cast<int>(std::lround(1.0 / step));
  for (int i = 0; i <= n; ++i) {
    for (int j = 0; j <= n; ++j) {
      out.push_back(sample(Eigen::Vector3d(-0.5 + i * step, -0.5 + j * step, 0),
                           Eigen::Vector3d(step, 0, 0), Eigen::Vector3d(0, step, 0)));
    }
  }
  return out;
}

// A sphere of radius r at c, samples about `step` apart on latitude rings.
std::vector<SliceSample> sphere(const Eigen::Vector3d& c, double r, double step) {
  std::vector<SliceSample> out;
  const int rings = static_cast<int>(std::ceil(M_PI * r / step));
  for (int i = 0; i <= rings; ++i) {
    const double th = M_PI * i / rings;
    const int around = std::max(1, static_cast<int>(std::ceil(2 * M_PI * r * std::sin(th) / step)));
    for (int k = 0; k < around; ++k) {
      const double ph = 2 * M_PI * k / around;
      const Eigen::Vector3d n(std::sin(th) * std::cos(ph), std::cos(th),
                              std::sin(th) * std::sin(ph));
      const Eigen::Vector3d e1 = Eigen::Vector3d(-std::sin(ph), 0, std::cos(ph));  // along the ring
      const Eigen::Vector3d e2 = n.cross(e1).normalized();
      // Oriented outwards: e1 x e2 = n.
      out.push_back(sample(c + r * n, step * e1, step * e2));
    }
  }
  return out;
}

struct Acne {
  int lit_pixels = 0;  // the caster's pixels that face the light, away from its rim
  int shadowed = 0;    // of those, shadow > 0.05
};

// Renders `samples` from `view` with a directional light travelling along `dir`; counts
// the pixels of the caster that face the light (is_lit: from the point the pixel shows),
// not within one pixel of its silhouette, and those of them the shadow darkens.
Acne acne(const std::vector<SliceSample>& samples, const Camera& view, const Eigen::Vector3d& dir,
          int map_size, const std::function<bool(const Eigen::Vector3d&)>& is_lit) {
  SplatOptions so;
  so.keep_nearest_depth = true;
  Image img;
  splat_render(samples, view, so, &img, nullptr);
  ShadowLight light;
  light.kind = ShadowLight::Kind::kDirectional;
  light.direction = dir;
  ShadowOptions opt;
  opt.map_size = map_size;
  apply_shadows(samples, view, light, opt, so, &img);
  Acne a;
  const Eigen::Matrix3d Kinv = view.K.inverse();
  auto opaque = [&](int x, int y) {
    return x >= 0 && y >= 0 && x < view.width && y < view.height &&
           img.rgba[4 * (static_cast<size_t>(y) * view.width + x) + 3] > 0.99f;
  };
  for (int y = 0; y < view.height; ++y) {
    for (int x = 0; x < view.width; ++x) {
      bool inner = true;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) inner = inner && opaque(x + dx, y + dy);
      }
      if (!inner) continue;
      const size_t i = static_cast<size_t>(y) * view.width + x;
      const double z = img.z[i];
      const Eigen::Vector3d X =
          view.R.transpose() * (z * (Kinv * Eigen::Vector3d(x, y, 1.0)) - view.t);
      if (!is_lit(X)) continue;
      ++a.lit_pixels;
      a.shadowed += img.shadow[i] > 0.05f;
    }
  }
  return a;
}

TEST(Shadow, ALitQuadDoesNotShadowItself) {
  const std::vector<SliceSample> q = quad(0.005);
  int worst = 0;
  for (double view_deg : {0.0, 50.0}) {
    const Eigen::Vector3d eye(2.0 * std::sin(view_deg * M_PI / 180), 0.1,
                              2.0 * std::cos(view_deg * M_PI / 180));
    const Camera view =
        pinhole(320, 240, 50, look_at(0, eye, Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0, 1, 0)));
    for (double light_deg : {0.0, 45.0, 60.0, 75.0}) {
      for (int map : {512, 1024, 4096}) {
        const double t = light_deg * M_PI / 180;
        const Eigen::Vector3d dir(std::sin(t), -0.2 * std::sin(t),
                                  -std::cos(t));  // towards -z: onto the front
        const Acne a = acne(q, view, dir, map, [](const Eigen::Vector3d&) { return true; });
        ASSERT_GT(a.lit_pixels, 2000);
        std::printf(
            "[ figures  ] quad seen at %2.0f deg, lit at %2.0f deg, map %4d: %d of %d pixels "
            "self-shadowed\n",
            view_deg, light_deg, map, a.shadowed, a.lit_pixels);
        worst = std::max(worst, a.shadowed);
        EXPECT_EQ(a.shadowed, 0) << "view " << view_deg << ", light " << light_deg << ", map "
                                 << map;
      }
    }
  }
}

TEST(Shadow, ALitSphereDoesNotShadowItsLitHalf) {
  const Eigen::Vector3d c(0, 0, 0);
  const double r = 0.3;
  const std::vector<SliceSample> s = sphere(c, r, 0.006);
  const Camera view = pinhole(
      320, 240, 40, look_at(0, Eigen::Vector3d(0.4, 0.3, 1.6), c, Eigen::Vector3d(0, 1, 0)));
  for (const Eigen::Vector3d& dir :
       {Eigen::Vector3d(0, 0, -1), Eigen::Vector3d(1, -1, -1), Eigen::Vector3d(-1, -0.3, -0.5)}) {
    const Eigen::Vector3d l = -dir.normalized();  // towards the light
    for (int map : {512, 2048}) {
      const Acne a = acne(s, view, dir, map, [&](const Eigen::Vector3d& X) {
        return (X - c).normalized().dot(l) > 0.2;
      });
      ASSERT_GT(a.lit_pixels, 1000);
      std::printf(
          "[ figures  ] sphere lit along (%.1f, %.1f, %.1f), map %4d: %d of %d lit pixels "
          "self-shadowed\n",
          dir.x(), dir.y(), dir.z(), map, a.shadowed, a.lit_pixels);
      EXPECT_EQ(a.shadowed, 0) << "light " << dir.transpose() << ", map " << map;
    }
  }
}

// The visible surface of a magnified caster is its near side (issue 44's see-through
// foreground): a sphere sampled 1.9 px apart in the view shows, at every pixel away from
// its rim, a point on its near half, never one farther in (at a core of one standard
// deviation, 65 % of them showed its far side through the gaps between the near cores).
TEST(Shadow, AMagnifiedSurfaceShowsItsNearSideNotWhatIsBehindIt) {
  const Eigen::Vector3d c(0, 0, 0);
  const double r = 0.3;
  const std::vector<SliceSample> s = sphere(c, r, 0.006);
  const Camera view = pinhole(
      320, 240, 40, look_at(0, Eigen::Vector3d(0.4, 0.3, 1.6), c, Eigen::Vector3d(0, 1, 0)));
  for (double radius : {2.0, 1.0}) {
    SplatOptions so;
    so.surface_radius = radius;
    Image img;
    splat_render(s, view, so, &img, nullptr);
    int shown = 0, farther = 0;
    const Eigen::Matrix3d Kinv = view.K.inverse();
    for (int y = 1; y + 1 < view.height; ++y) {
      for (int x = 1; x + 1 < view.width; ++x) {
        bool inner = true;
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx)
            inner = inner && img.rgba[4 * ((y + dy) * view.width + x + dx) + 3] > 0.99f;
        }
        if (!inner) continue;
        const size_t i = static_cast<size_t>(y) * view.width + x;
        const Eigen::Vector3d X =
            view.R.transpose() * (img.z[i] * (Kinv * Eigen::Vector3d(x, y, 1.0)) - view.t);
        ++shown;
        farther += (X - c).norm() < 0.97 * r;  // inside: a blend with the far side
      }
    }
    std::printf(
        "[ figures  ] surface_radius %.1f: %d of %d pixels of the sphere show a point inside it\n",
        radius, farther, shown);
    ASSERT_GT(shown, 15000);
    if (radius == 2.0) {
      EXPECT_EQ(farther, 0) << "the default shows the near side everywhere";
    }
    if (radius == 1.0) {
      EXPECT_GT(farther, shown / 4) << "the old core: see-through (the test can fail)";
    }
  }
}

}  // namespace
}  // namespace hv
