// Real data: Breakdancers cam0 back-projected and reprojected into cam1 must agree in
// colour (shared/data/msr_breakdancers_2cam/README.md: about 5.8 with the right
// conventions, about 8 if world z is taken for camera depth).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "ingest/ingest.h"
#include "tests/support/test_support.h"

namespace hv {
namespace {

struct Reprojection {
  double mae = 0;
  double coverage = 0;  // share of cam0 surfels landing inside cam1
};

Reprojection reproject(const Capture& cap, bool world_z) {
  FrameImages im0, im1;
  EXPECT_TRUE(load_camera_frame(cap, 0, 0, &im0).is_ok());
  EXPECT_TRUE(load_camera_frame(cap, 1, 0, &im1).is_ok());
  std::vector<Hypersurfel> s;
  BackprojectStats st;
  backproject_view(cap.cameras[0].camera, 0, im0, world_z, 0.0f, BackprojectOptions{}, &s, &st);
  const Camera& cam1 = cap.cameras[1].camera;
  double err = 0;
  size_t n = 0;
  for (const Hypersurfel& h : s) {
    double u, v, z;
    if (!cam1.project(Eigen::Vector3d(h.position[0], h.position[1], h.position[2]), &u, &v, &z))
      continue;
    const long col = std::lround(u), row = std::lround(cam1.row_of_v(v));
    if (col < 0 || col >= cam1.width || row < 0 || row >= cam1.height) continue;
    const uint8_t* c1 = &im1.rgb[3 * (static_cast<size_t>(row) * cam1.width + col)];
    for (int k = 0; k < 3; ++k) err += std::abs(int(h.colour[k]) - int(c1[k]));
    ++n;
  }
  Reprojection r;
  r.mae = n ? err / (3.0 * n) : 1e9;
  r.coverage = s.empty() ? 0 : double(n) / s.size();
  return r;
}

TEST(MsrReprojection, Cam0IntoCam1ColourErrorIsSmall) {
  const std::string root = test::shared_data() + "/msr_breakdancers_2cam";
  MsrImportOptions opt;
  opt.calib_path = root + "/calibParams-breakdancers-cam0-cam1.txt";
  Capture cap;
  Status s = import_msr(opt, &cap);
  ASSERT_TRUE(s.is_ok()) << s.to_string();
  ASSERT_EQ(cap.cameras.size(), 2u);
  EXPECT_EQ(cap.first_frame, 0);
  EXPECT_EQ(cap.last_frame, 0) << "cam1 has only frame 0";
  EXPECT_EQ(cap.cameras[0].camera.width, 1024);

  const Reprojection right = reproject(cap, true);
  const Reprojection wrong = reproject(cap, false);  // world z taken as camera depth
  std::printf(
      "[ figures  ] MSR cam0->cam1 mean abs RGB error: %.3f (coverage %.1f%%); "
      "ignoring the world-z convention: %.3f\n",
      right.mae, 100 * right.coverage, wrong.mae);
  EXPECT_LE(right.mae, 6.5);
  EXPECT_GT(right.coverage, 0.9);
  EXPECT_GT(wrong.mae, right.mae + 1.0) << "the test must tell the conventions apart";
}

TEST(MsrReprojection, ImportedManifestIngestsBothCameras) {
  const std::string root = test::shared_data() + "/msr_breakdancers_2cam";
  MsrImportOptions opt;
  opt.calib_path = root + "/calibParams-breakdancers-cam0-cam1.txt";
  opt.cameras = {0};
  Capture cap;
  ASSERT_TRUE(import_msr(opt, &cap).is_ok());
  EXPECT_EQ(cap.last_frame, 1) << "cam0 alone has frames 0 and 1";
  opt.cameras = {3};
  EXPECT_FALSE(import_msr(opt, &cap).is_ok());
}

}  // namespace
}  // namespace hv
