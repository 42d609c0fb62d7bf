// Novel views against ground truth (docs/rendering.md, "Novel views"): hv synth's truth
// views, which no capture camera has, rendered from every camera of the default
// synthetic capture and scored by the quality workload's own code (bench/quality.h).
#include <gtest/gtest.h>

#include <cstdio>

#include "bench/quality.h"
#include "ingest/synth/synth.h"
#include "tests/support/test_support.h"

namespace hv {
namespace {

TEST(NovelView, TruthViewsLieWhereTheyAreDocumented) {
  test::ScratchDir d("truth-views");
  SynthOptions o;
  o.width = 64;
  o.height = 48;
  o.frames = 2;
  o.truth_views = {"midway", "above", "dolly"};
  Capture cap, truth;
  ASSERT_TRUE(synthesise(o, d.path(), &cap).is_ok());
  ASSERT_TRUE(load_capture(d / "truth/views.toml", &truth).is_ok());
  ASSERT_EQ(truth.camera_names(), "mid01, mid12, mid23, above, dolly");
  EXPECT_EQ(truth.last_frame, 1);
  // mid01: as far from cam0 as from cam1, on the rig's circle, at its height.
  const Eigen::Vector3d c0 = cap.cameras[0].camera.centre(), c1 = cap.cameras[1].camera.centre();
  const Eigen::Vector3d m = truth.cameras[0].camera.centre();
  EXPECT_NEAR((m - c0).norm(), (m - c1).norm(), 1e-9);
  EXPECT_NEAR(m.y(), c0.y(), 1e-9);
  EXPECT_GT((m - 0.5 * (c0 + c1)).norm(), 0.01);  // on the arc, not the chord
  // above: over the middle of the rig; dolly: nearer the room's centre than any camera.
  EXPECT_NEAR(truth.cameras[3].camera.centre().y() - c0.y(), 1.6, 1e-9);
  const Eigen::Vector3d target(0.0, 0.9, -0.9);
  EXPECT_LT((truth.cameras[4].camera.centre() - target).norm(), 0.61 * (c0 - target).norm());
  // Ground truth: no holes, and the ids of the scene.
  FrameImages img;
  ASSERT_TRUE(load_camera_frame(truth, 1, 1, &img).is_ok());
  size_t holes = 0, figure = 0;
  for (size_t i = 0; i < img.depth.size(); ++i) {
    holes += !(img.depth[i] > 0);
    figure += img.ids[i] == kSynthFigure;
  }
  EXPECT_EQ(holes, 0u);
  EXPECT_GT(figure, 20u);
}

// At the default capture (4 cameras, 320 x 240, frame 0) rendered into the five truth
// views from all four cameras: the foreground is not seen through, what a camera saw is
// covered, and the picture holds today's quality (the floors are today's figures less a
// margin; docs/rendering.md has them).
TEST(NovelView, TruthViewsAreSolidCoveredAndSharp) {
  test::ScratchDir d("novel-view");
  SynthOptions so;
  so.frames = 1;
  so.truth_views = {"midway", "above", "dolly"};
  Capture cap, truth;
  ASSERT_TRUE(synthesise(so, d / "capture", &cap).is_ok());
  ASSERT_TRUE(load_capture(d / "capture/truth/views.toml", &truth).is_ok());
  bench::QualityOptions o;
  o.truth_views = &truth;
  std::vector<bench::QualityRow> rows;
  ASSERT_TRUE(bench::leave_one_out(cap, o, d / "scratch", &rows).is_ok());
  double truth_mean = 0;
  size_t views = 0;
  for (const bench::QualityRow& r : rows) {
    std::printf("%-6s %s PSNR %.2f dB, SSIM %.3f, covers %.2f %% of what a camera saw\n",
                r.camera.c_str(), r.truth_view ? "truth view   " : "left-one-out", r.psnr, r.ssim,
                100 * r.coverage_seen);
    size_t foreground_px = 0, see_through = 0;
    for (const bench::ObjectQuality& q : r.objects) {
      std::printf("    %-7s %7zu px  PSNR %.2f dB  covers %.2f %%  seen through at %zu px\n",
                  synth_object_name(q.id).c_str(), q.valid_px, q.psnr, 100 * q.coverage_seen,
                  q.wrong_id_px);
      if (q.id == kSynthFloor || q.id == kSynthWalls) continue;
      foreground_px += q.valid_px;
      see_through += q.wrong_id_px;
      if (!r.truth_view) continue;
      if (q.id == kSynthFigure) EXPECT_EQ(q.wrong_id_px, 0u) << r.camera;
      if (q.seen_px >= 100) EXPECT_GE(q.coverage_seen, 0.985) << r.camera << " " << q.id;
    }
    if (!r.truth_view) continue;
    ++views;
    truth_mean += r.psnr;
    // The foreground (table, ball, figure) seen through at under 0.1 % of its pixels
    // beyond a one-pixel rim (6 px of 39,232 in all five views today).
    EXPECT_LE(see_through * 1000, foreground_px) << r.camera;
    EXPECT_GE(r.coverage_seen, 0.994) << r.camera;
    EXPECT_GE(r.psnr, 31.0) << r.camera;
    EXPECT_GE(r.ssim, 0.90) << r.camera;
  }
  ASSERT_EQ(views, 5u);
  EXPECT_GE(truth_mean / views, 31.6);
}

}  // namespace
}  // namespace hv
