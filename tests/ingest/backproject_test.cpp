// Back-projection (paper Eq. 1-2) against analytic surfaces with known depth.
#include "ingest/backproject.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <functional>

namespace hv {
namespace {

using Eigen::Vector3d;

Camera test_camera(bool bottom_left = false) {
  Camera c;
  c.name = "test";
  c.width = 96;
  c.height = 72;
  c.K << 120, 0, 47.5, 0, 118, 35.5, 0, 0, 1;
  c.R = Eigen::AngleAxisd(0.2, Vector3d(0, 1, 0)).toRotationMatrix() *
        Eigen::AngleAxisd(-0.1, Vector3d(1, 0, 0)).toRotationMatrix();
  c.t = Vector3d(0.3, -0.2, 0.5);
  c.bottom_left_origin = bottom_left;
  return c;
}

// Renders the depth (camera z, or world z) of a surface given by a ray intersector.
FrameImages render(const Camera& cam, bool world_z,
                   const std::function<double(const Vector3d& o, const Vector3d& d)>& hit) {
  FrameImages img;
  img.width = cam.width;
  img.height = cam.height;
  img.rgb.assign(static_cast<size_t>(cam.width) * cam.height * 3, 128);
  img.depth.assign(static_cast<size_t>(cam.width) * cam.height, 0.0f);
  const Vector3d c = cam.centre();
  for (int row = 0; row < cam.height; ++row) {
    for (int u = 0; u < cam.width; ++u) {
      const Vector3d r = cam.ray(u, cam.v_of_row(row));  // x = d r + c
      const double s = hit(c, r);
      if (s > 0)
        img.depth[static_cast<size_t>(row) * cam.width + u] =
            static_cast<float>(world_z ? (c + s * r).z() : s);
    }
  }
  return img;
}

double angle_deg(const Vector3d& a, const Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
}

Vector3d v3(const float* p) { return Vector3d(p[0], p[1], p[2]); }

struct PlaneCase {
  bool world_z;
  bool bottom_left;
};

class PlaneTest : public ::testing::TestWithParam<PlaneCase> {};

TEST_P(PlaneTest, PositionsTangentsAndNormalsMatchTheAnalyticPlane) {
  const Camera cam = test_camera(GetParam().bottom_left);
  const Vector3d n0 = Vector3d(0.2, 0.1, -1).normalized();  // plane n0 . x = k
  const Vector3d on_plane = cam.centre() + 3.0 * Vector3d(cam.R.row(2));
  const double k = n0.dot(on_plane);
  auto hit = [&](const Vector3d& o, const Vector3d& d) { return (k - n0.dot(o)) / n0.dot(d); };
  const FrameImages img = render(cam, GetParam().world_z, hit);
  std::vector<Hypersurfel> out;
  BackprojectStats stats;
  backproject_view(cam, 3, img, GetParam().world_z, 0.5f, BackprojectOptions{}, &out, &stats);
  EXPECT_EQ(stats.holes, 0u);
  EXPECT_EQ(stats.rejected_grazing + stats.rejected_discontinuity, 0u);
  ASSERT_EQ(out.size(), static_cast<size_t>(cam.width * cam.height));

  const Vector3d c = cam.centre();
  const Vector3d facing = n0.dot(c) > k ? n0 : Vector3d(-n0);
  double worst_pos = 0, worst_normal = 0, worst_t1 = 0, worst_t2 = 0;
  size_t i = 0;
  for (int row = 0; row < cam.height; ++row) {
    for (int u = 0; u < cam.width; ++u, ++i) {
      const Hypersurfel& s = out[i];
      const double v = cam.v_of_row(row);
      auto exact = [&](double uu, double vv) {
        const Vector3d r = cam.ray(uu, vv);
        return Vector3d(c + hit(c, r) * r);
      };
      worst_pos = std::max(worst_pos, (v3(s.position) - exact(u, v)).norm());
      worst_normal = std::max(worst_normal, angle_deg(v3(s.normal), facing));
      // Tangents are the footprint of one pixel step: the finite differences
      // x(u+1, v) - x(u, v) and x(u, v+1) - x(u, v) of Eq. (1)-(2) (exact for a plane up to
      // the curvature of d(u), so compare relatively).
      const Vector3d fd1 = exact(u + 1, v) - exact(u, v), fd2 = exact(u, v + 1) - exact(u, v);
      worst_t1 = std::max(worst_t1, (v3(s.t1) - fd1).norm() / fd1.norm());
      worst_t2 = std::max(worst_t2, (v3(s.t2) - fd2).norm() / fd2.norm());
      ASSERT_EQ(s.t, 0.5f);
      ASSERT_EQ(s.camera, 3);
    }
  }
  EXPECT_LT(worst_pos, 1e-4) << "positions within 0.1 mm";
  EXPECT_LT(worst_normal, 1.0) << "normals within 1 degree";
  EXPECT_LT(worst_t1, 0.01) << "t1 within 1% of the finite difference";
  EXPECT_LT(worst_t2, 0.01) << "t2 within 1% of the finite difference";
}

INSTANTIATE_TEST_SUITE_P(DepthConventions, PlaneTest,
                         ::testing::Values(PlaneCase{false, false}, PlaneCase{true, false},
                                           PlaneCase{false, true}, PlaneCase{true, true}),
                         [](const auto& info) {
                           return std::string(info.param.world_z ? "WorldZ" : "CameraZ") +
                                  (info.param.bottom_left ? "BottomLeft" : "TopLeft");
                         });

TEST(Backproject, TangentsFollowEquationOneAndTwoLiterally) {
  const Camera cam = test_camera();
  const Vector3d n0 = Vector3d(0.0, 0.3, -1).normalized();
  const double k = n0.dot(cam.centre() + 2.5 * Vector3d(cam.R.row(2)));
  const FrameImages img = render(cam, false, [&](const Vector3d& o, const Vector3d& d) {
    return (k - n0.dot(o)) / n0.dot(d);
  });
  std::vector<Hypersurfel> out;
  BackprojectStats stats;
  backproject_view(cam, 0, img, false, 0.0f, BackprojectOptions{}, &out, &stats);
  const Eigen::Matrix3d c_inv = cam.R.transpose() * cam.K.inverse();
  const int u = 40, row = 30;
  const auto d = [&](int uu, int rr) {
    return double(img.depth[static_cast<size_t>(rr) * cam.width + uu]);
  };
  const double du = 0.5 * (d(u + 1, row) - d(u - 1, row)),
               dv = 0.5 * (d(u, row + 1) - d(u, row - 1));
  // Eq. (1): t1 = C^-1 (d (1,0,0)^T + d_u (u+1, v, 1)^T); Eq. (2) likewise.
  const Vector3d t1 = c_inv * (d(u, row) * Vector3d(1, 0, 0) + du * Vector3d(u + 1, row, 1));
  const Vector3d t2 = c_inv * (d(u, row) * Vector3d(0, 1, 0) + dv * Vector3d(u, row + 1, 1));
  const Hypersurfel& s = out[static_cast<size_t>(row) * cam.width + u];
  EXPECT_LT((v3(s.t1) - t1).norm(), 1e-6);
  EXPECT_LT((v3(s.t2) - t2).norm(), 1e-6);
}

TEST(Backproject, SphereNormalsAreRadial) {
  const Camera cam = test_camera();
  const Vector3d centre = cam.centre() + 3.0 * Vector3d(cam.R.row(2));
  const double radius = 0.8;
  auto hit = [&](const Vector3d& o, const Vector3d& d) {
    const Vector3d oc = o - centre;
    const double a = d.squaredNorm(), b = oc.dot(d), cc = oc.squaredNorm() - radius * radius;
    const double h = b * b - a * cc;
    return h < 0 ? -1.0 : (-b - std::sqrt(h)) / a;
  };
  const FrameImages img = render(cam, false, hit);
  std::vector<Hypersurfel> out;
  BackprojectStats stats;
  backproject_view(cam, 0, img, false, 0.0f, BackprojectOptions{}, &out, &stats);
  ASSERT_GT(out.size(), 1000u);
  double worst_pos = 0, worst_normal = 0;
  size_t interior = 0;
  for (const Hypersurfel& s : out) {
    const Vector3d p = v3(s.position);
    worst_pos = std::max(worst_pos, std::abs((p - centre).norm() - radius));
    const Vector3d radial = p - centre;
    // Away from the silhouette the tangent plane is well sampled.
    if (!(s.flags & kFlagBoundary) && angle_deg(radial, cam.centre() - p) < 60) {
      worst_normal = std::max(worst_normal, angle_deg(v3(s.normal), radial));
      ++interior;
    }
  }
  EXPECT_GT(interior, 500u);
  EXPECT_LT(worst_pos, 1e-4);
  EXPECT_LT(worst_normal, 1.0);
}

TEST(Backproject, EdgesAreFlaggedSliversRejectedAndGrazingSurfacesClampedOrDropped) {
  const Camera cam = test_camera();
  FrameImages img;
  img.width = cam.width;
  img.height = cam.height;
  img.rgb.assign(static_cast<size_t>(cam.width) * cam.height * 3, 200);
  img.depth.assign(static_cast<size_t>(cam.width) * cam.height, 2.0f);
  for (int row = 0; row < cam.height; ++row) {
    for (int u = cam.width / 2; u < cam.width; ++u)
      img.depth[row * cam.width + u] = 3.0f;  // a step
  }
  img.depth[10 * cam.width + 10] = 0.0f;  // a hole
  img.depth[20 * cam.width + 20] = 5.0f;  // a one-pixel island: no continuous neighbour
  std::vector<Hypersurfel> out;
  BackprojectStats stats;
  backproject_view(cam, 0, img, false, 0.0f, BackprojectOptions{}, &out, &stats);
  EXPECT_EQ(stats.holes, 1u);
  EXPECT_EQ(stats.rejected_discontinuity, 1u) << "only the island lacks continuous neighbours";
  // Boundary: the near (2 m) column at the step and the far island's 4 neighbours; the
  // far side of the step is not a silhouette, nor is a one-pixel hole.
  EXPECT_EQ(stats.boundary, static_cast<uint64_t>(cam.height + 4));
  for (int i = 0; i < 3; ++i) img.depth[40 * cam.width + 10 + i] = 0.0f;  // a 3-pixel gap
  std::vector<Hypersurfel> out3;
  BackprojectStats st3;
  backproject_view(cam, 0, img, false, 0.0f, BackprojectOptions{}, &out3, &st3);
  EXPECT_EQ(st3.boundary, stats.boundary + 2) << "a wider hole is a silhouette on both sides";
  for (const Hypersurfel& s : out) EXPECT_EQ(s.colour[0], 200);

  // A plane seen almost edge-on: pixels whose view ray meets it at more than the limit
  // (80 degrees) are kept by default (grazing = clamp), turned to the limit, so their
  // footprint spans their pixel but at most 1 / cos(80 degrees) pixels along the surface;
  // with grazing = drop they are dropped. No sample is steeper than the limit either way.
  const Vector3d fwd = cam.R.row(2);
  const Vector3d n0 = (Vector3d(cam.R.row(0)) + 0.05 * fwd).normalized();
  const double k = n0.dot(cam.centre() + 3.0 * fwd);
  const FrameImages graze = render(cam, false, [&](const Vector3d& o, const Vector3d& d) {
    const double s = (k - n0.dot(o)) / n0.dot(d);
    return s > 0 && s < 50 ? s : -1.0;
  });
  std::vector<Hypersurfel> out2, kept;
  BackprojectStats st2, st_kept;
  BackprojectOptions drop;
  drop.grazing = BackprojectOptions::Grazing::kDrop;
  backproject_view(cam, 0, graze, false, 0.0f, drop, &out2, &st2);
  backproject_view(cam, 0, graze, false, 0.0f, BackprojectOptions{}, &kept, &st_kept);
  EXPECT_GT(st2.rejected_grazing, 100u);
  EXPECT_EQ(st2.clamped_grazing, 0u);
  EXPECT_EQ(st_kept.rejected_grazing, 0u);
  EXPECT_EQ(st_kept.clamped_grazing, st2.rejected_grazing);
  EXPECT_EQ(kept.size(), out2.size() + st2.rejected_grazing);
  double longest = 0, steepest = 0;
  for (const auto* set : {&out2, &kept}) {
    for (const Hypersurfel& s : *set) {
      const double a = angle_deg(v3(s.normal), cam.centre() - v3(s.position));
      EXPECT_LE(a, 80.0 + 1e-6);
      steepest = std::max(steepest, a);
    }
  }
  for (const Hypersurfel& s : kept) {  // each tangent against its pixel's step across the ray
    const Vector3d x = v3(s.position), c = cam.centre();
    const double d = (x - c).dot(Vector3d(cam.R.row(2)));
    const double step = d / cam.K(0, 0);
    longest = std::max({longest, v3(s.t1).norm() / step, v3(s.t2).norm() / step});
  }
  std::printf(
      "[ figures  ] a plane seen edge-on: %llu of %llu pixels steeper than 80 degrees, kept at 80 "
      "(steepest "
      "%.3f); longest tangent %.2f pixel steps (1 / cos 80 = %.2f)\n",
      static_cast<unsigned long long>(st_kept.clamped_grazing),
      static_cast<unsigned long long>(st_kept.pixels), steepest, longest,
      1 / std::cos(80 * M_PI / 180));
  EXPECT_LE(longest, 1.05 / std::cos(80 * M_PI / 180));
}

}  // namespace
}  // namespace hv
