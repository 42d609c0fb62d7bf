// Virtual cameras: look-at poses, keyframed paths (lerp + slerp), orbits.
#include "render/camera_path.h"

#include <gtest/gtest.h>

namespace hv {
namespace {

TEST(CameraPath, LookAtFacesTheTargetWithImageDownAlongWorldDown) {
  const CameraKey k =
      look_at(0, Eigen::Vector3d(0, 1, 3), Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(0, 1, 0));
  const Camera c = pinhole(640, 480, 60, k);
  double u, v, d;
  ASSERT_TRUE(c.project(Eigen::Vector3d(0, 1, 0), &u, &v, &d));
  EXPECT_NEAR(u, 319.5, 1e-9);
  EXPECT_NEAR(v, 239.5, 1e-9);
  EXPECT_NEAR(d, 3.0, 1e-12);
  ASSERT_TRUE(c.project(Eigen::Vector3d(0, 2, 0), &u, &v, &d));
  EXPECT_LT(v, 239.5) << "world up is image up";
  EXPECT_NEAR(c.K(0, 0), 320.0 / std::tan(M_PI / 6), 1e-9) << "60 degree horizontal field of view";
}

TEST(CameraPath, InterpolatesPositionsLinearlyAndOrientationsBySlerp) {
  CameraPath p;
  p.intrinsics = pinhole(64, 48, 60, CameraKey{});
  p.keys.push_back(
      look_at(0, Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, -1, 0)));
  p.keys.push_back(
      look_at(10, Eigen::Vector3d(2, 0, 0), Eigen::Vector3d(3, 0, 0), Eigen::Vector3d(0, -1, 0)));
  const Camera mid = p.at(5);
  EXPECT_LT((mid.centre() - Eigen::Vector3d(1, 0, 0)).norm(), 1e-12) << "lerp of positions";
  // Half-way between looking along +z and along +x: along (1, 0, 1)/sqrt 2.
  const Eigen::Vector3d fwd = mid.R.row(2).transpose();
  EXPECT_LT((fwd - Eigen::Vector3d(1, 0, 1).normalized()).norm(), 1e-9) << "slerp of orientations";
  EXPECT_LT((p.at(-3).centre() - Eigen::Vector3d(0, 0, 0)).norm(), 1e-12)
      << "clamped before the first key";
  EXPECT_LT((p.at(99).centre() - Eigen::Vector3d(2, 0, 0)).norm(), 1e-12)
      << "clamped after the last key";
  EXPECT_LT((mid.R * mid.R.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
}

TEST(CameraPath, OrbitKeepsItsRadiusAndLooksAtTheCentre) {
  const Eigen::Vector3d centre(0, 1, -1);
  const CameraPath p =
      CameraPath::orbit(pinhole(64, 48, 50, CameraKey{}), centre, 3.0, 0.5, -60, 60, 0, 23);
  for (double f : {0.0, 7.3, 11.5, 23.0}) {
    const Camera c = p.at(f);
    const Eigen::Vector3d o = c.centre() - centre;
    EXPECT_NEAR(std::hypot(o.x(), o.z()), 3.0, 0.05) << f;  // chords of the keyed arc
    EXPECT_NEAR(o.y(), 0.5, 1e-9);
    double u, v, d;
    ASSERT_TRUE(c.project(centre, &u, &v, &d));
    // Exact at keys; between them lerp and slerp disagree slightly (16 keys: < 0.1 px).
    EXPECT_NEAR(u, 31.5, 0.1) << f;
    EXPECT_NEAR(v, 23.5, 0.1) << f;
  }
}

}  // namespace
}  // namespace hv
