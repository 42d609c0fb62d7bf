// The synthetic capture is deterministic, geometrically exact, moving, and not
// separable by colour alone.
#include "ingest/synth/synth.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <set>

#include "ingest/ingest.h"
#include "tests/support/test_support.h"

namespace hv {
namespace {

SynthOptions small() {
  SynthOptions o;
  o.cameras = 2;
  o.width = 96;
  o.height = 72;
  o.frames = 6;
  return o;
}

TEST(Synth, SameSeedSameBytesAnyThreadCount) {
  test::ScratchDir a("synth-a"), b("synth-b");
  SynthOptions o = small();
  Capture ca, cb;
  o.threads = 1;
  ASSERT_TRUE(synthesise(o, a.path(), &ca).is_ok());
  o.threads = 2;
  ASSERT_TRUE(synthesise(o, b.path(), &cb).is_ok());
  for (const char* f : {"cam0/colour-0003.png", "cam1/depth-0005.exr", "cam1/ids-0000.png"}) {
    const std::string x = test::read_text(a / f), y = test::read_text(b / f);
    EXPECT_FALSE(x.empty()) << f;
    EXPECT_EQ(x, y) << f;
  }
  EXPECT_EQ(test::read_text(a / "capture.toml").size(), test::read_text(b / "capture.toml").size());
  o.seed = 2;
  Capture cc;
  test::ScratchDir c("synth-c");
  ASSERT_TRUE(synthesise(o, c.path(), &cc).is_ok());
  EXPECT_NE(test::read_text(a / "cam0/colour-0003.png"),
            test::read_text(c / "cam0/colour-0003.png"));
}

TEST(Synth, DepthMatchesTheSceneAndTheFigureMoves) {
  test::ScratchDir d("synth-geo");
  SynthOptions o = small();
  o.depth_noise = 0;
  o.hole_fraction = 0;
  Capture cap;
  ASSERT_TRUE(synthesise(o, d.path(), &cap).is_ok());
  Capture loaded;
  ASSERT_TRUE(load_capture(cap.path, &loaded).is_ok());
  double cx[2] = {0, 0};
  for (int frame : {0, 5}) {
    FrameImages img;
    ASSERT_TRUE(load_camera_frame(loaded, 0, frame, &img).is_ok());
    ASSERT_EQ(img.ids.size(), img.depth.size());
    const Camera& cam = loaded.cameras[0].camera;
    size_t figure = 0;
    double sum_u = 0;
    for (int row = 0; row < cam.height; row += 7) {
      for (int u = 0; u < cam.width; u += 5) {
        const size_t i = static_cast<size_t>(row) * cam.width + u;
        const Eigen::Vector3d r = cam.ray(u, row);
        const Eigen::Vector3d c = cam.centre();
        double dist, n[3], alb[3];
        const double o3[3] = {c.x(), c.y(), c.z()}, d3[3] = {r.x(), r.y(), r.z()};
        const uint32_t id = synth_trace(frame / o.fps, o3, d3, &dist, n, alb);
        ASSERT_EQ(id, img.ids[i]) << "pixel " << u << "," << row;
        if (id != kSynthNone) {
          // depth image = camera z of the hit; r has camera z = 1.
          EXPECT_NEAR(img.depth[i], dist / r.norm(), 1e-4 * dist);
        }
      }
    }
    for (size_t i = 0; i < img.ids.size(); ++i) {
      if (img.ids[i] == kSynthFigure) {
        ++figure;
        sum_u += i % cam.width;
      }
    }
    ASSERT_GT(figure, 50u) << "the figure is in view at frame " << frame;
    cx[frame == 0 ? 0 : 1] = sum_u / figure;
  }
  EXPECT_GT(std::abs(cx[1] - cx[0]), 1.0) << "the figure moves across the image";
}

// Most figure pixels have a colour that also occurs in the room (8-level bins): a colour
// model alone cannot cut the figure out.
TEST(Synth, ColourAloneDoesNotSeparateTheFigure) {
  test::ScratchDir d("synth-col");
  SynthOptions o = small();
  o.width = 192;
  o.height = 144;
  o.frames = 1;
  Capture cap;
  ASSERT_TRUE(synthesise(o, d.path(), &cap).is_ok());
  FrameImages img;
  ASSERT_TRUE(load_camera_frame(cap, 0, 0, &img).is_ok());
  std::set<int> room;
  for (size_t i = 0; i < img.ids.size(); ++i) {
    if (img.ids[i] != kSynthFigure && img.ids[i] != kSynthNone) {
      room.insert((img.rgb[3 * i] / 8) << 10 | (img.rgb[3 * i + 1] / 8) << 5 |
                  img.rgb[3 * i + 2] / 8);
    }
  }
  size_t figure = 0, shared = 0;
  for (size_t i = 0; i < img.ids.size(); ++i) {
    if (img.ids[i] != kSynthFigure) continue;
    ++figure;
    shared += room.count((img.rgb[3 * i] / 8) << 10 | (img.rgb[3 * i + 1] / 8) << 5 |
                         img.rgb[3 * i + 2] / 8);
  }
  ASSERT_GT(figure, 200u);
  std::printf("[ figures  ] %.1f%% of figure pixels share a colour bin with the room\n",
              100.0 * shared / figure);
  EXPECT_GT(double(shared) / figure, 0.6);
}

// The second scene: the lounge's sofa, plant and floor are where they are defined, its
// ball rolls along +x at 0.8 m/s, and the room's table and figure are not in it.
TEST(Synth, TheLoungeHoldsASofaAPlantAndARollingBall) {
  auto hit = [](double time, Eigen::Vector3d o, Eigen::Vector3d d, double* dist = nullptr) {
    d.normalize();
    double t = 0, n[3], a[3];
    const uint32_t id = synth_trace(time, o.data(), d.data(), &t, n, a, SynthScene::kLounge);
    if (dist) *dist = t;
    return id;
  };
  const Eigen::Vector3d down(0, -1, 0);
  double t = 0;
  EXPECT_EQ(hit(0, {-0.7, 2, -2.0}, down, &t), kSynthSofa);
  EXPECT_NEAR(t, 2 - 0.45, 1e-9) << "the seat's top";
  EXPECT_EQ(hit(0, {1.6, 3, -2.1}, down), kSynthPlant);
  EXPECT_EQ(hit(0, {1.0, 2, 1.0}, down, &t), kSynthFloor);
  EXPECT_NEAR(t, 2, 1e-9);
  EXPECT_EQ(hit(0, {-1.0, 2, -0.8}, down), kSynthRoller);
  EXPECT_EQ(hit(1, {-1.0, 2, -0.8}, down), kSynthFloor) << "a second later it has rolled on";
  EXPECT_EQ(hit(1, {-0.2, 2, -0.8}, down), kSynthRoller);
  // Nothing of the room's furniture or figure: the room's table and figure rays hit the floor.
  EXPECT_EQ(hit(0, {-1.3, 2, -2.0}, down), kSynthSofa)
      << "the sofa stands where the room's table did";
  EXPECT_EQ(hit(0, {-1.1, 2.5, -0.6}, down), kSynthFloor);
  // And the room is unchanged by it.
  double o3[3] = {-1.3, 2, -2.0}, d3[3] = {0, -1, 0}, n[3], a[3];
  EXPECT_EQ(synth_trace(0, o3, d3, &t, n, a), kSynthTable);
}

}  // namespace
}  // namespace hv
