// The compositing shot of docs/examples (select-figure.toml, then fig10-12.toml) at small
// size: the room's figure cut out by graph cut, pasted into the lounge with a clone, a
// poster and a video on the walls, the lounge's ball cut out and replaced by a textured
// teapot following its path, shadows and a camera path. Every frame is written, and the
// frames show what the job composes, and not the ball.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "ingest/synth/props.h"
#include "ops/edit.h"
#include "ops/media.h"
#include "ops/select.h"
#include "tests/support/synth_store.h"
#include "tests/support/test_support.h"

namespace hv {
namespace {

namespace OIIO = OIIO_NAMESPACE;

// One channel of an EXR, by name (empty if missing).
std::vector<float> exr_channel(const std::string& path, const std::string& name) {
  auto in = OIIO::ImageInput::open(path);
  if (!in) return {};
  const auto& names = in->spec().channelnames;
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end()) return {};
  const int c = static_cast<int>(it - names.begin());
  std::vector<float> v(in->spec().image_pixels());
  if (!in->read_image(0, 0, c, c + 1, OIIO::TypeDesc::FLOAT, v.data())) return {};
  return v;
}

TEST(Shot, TheCompositingShotRunsAndShowsWhatItComposes) {
  test::ScratchDir d("shot");
  SynthOptions o = test::synth_options(2, 96, 72, 8);
  test::SynthStore room(o);
  o.scene = SynthScene::kLounge;
  test::SynthStore lounge(o);
  const std::string examples = std::string(HV_SOURCE_DIR) + "/docs/examples";
  test::RunResult r =
      test::run_hv("run -q " + examples + "/select-figure.toml --set store=" + room.store +
                   " --journal " + d / "select.journal");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  SynthProps props;
  ASSERT_TRUE(write_synth_props(d / "props", &props).is_ok());
  r = test::run_hv("run -q " + examples + "/fig10-12.toml --set room=" + room.store +
                   " --set store=" + lounge.store + " --set props=" + d / "props" +
                   " --set out=" + d / "out" + " --journal " + d / "shot.journal");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // hv log: the paste, the clone and the two media steps, in order.
  r = test::run_hv("log --json " + lounge.store);
  const auto log = nlohmann::json::parse(r.output);
  std::vector<std::string> ops;
  for (const auto& v : log) {
    if (v.at("note").is_object() && v.at("note").contains("op"))
      ops.push_back(v.at("note").value("op", ""));
  }
  EXPECT_EQ(ops, (std::vector<std::string>{"ops.select.graphcut", "edit.paste", "edit.clone",
                                           "composite.image", "composite.video", "composite.mesh",
                                           "edit.transform", "edit.delete"}));
  // Every frame, as EXR and PNG; the middle one shows the actor (label 5), the poster
  // and the screen (their own labels, from kMediaLabelBase), and shadows.
  for (int f = 0; f < 8; ++f) {
    char name[64];
    std::snprintf(name, sizeof(name), "out/shot-%04d", f);
    EXPECT_TRUE(std::filesystem::exists(d / (std::string(name) + ".png"))) << name;
    EXPECT_TRUE(std::filesystem::exists(d / (std::string(name) + ".exr"))) << name;
  }
  const auto id = exr_channel(d / "out/shot-0004.exr", "id");
  const auto shadow = exr_channel(d / "out/shot-0004.exr", "shadow");
  ASSERT_FALSE(id.empty());
  ASSERT_EQ(shadow.size(), id.size());
  const auto rgb = exr_channel(d / "out/shot-0004.exr", "B");
  ASSERT_EQ(rgb.size(), id.size());
  int actor = 0, media = 0, shaded = 0, ball = 0;
  std::map<uint32_t, int> media_labels;
  for (size_t i = 0; i < id.size(); ++i) {
    const uint32_t l = static_cast<uint32_t>(id[i]);
    actor += l == kSynthFigure;
    ball += l == kSynthRoller;
    if (l >= kMediaLabelBase) ++media, ++media_labels[l];
    shaded += shadow[i] > 0.1f;
  }
  // The teapot is the last object inserted: the largest media label.
  ASSERT_EQ(media_labels.size(), 3u) << "the poster, the screen and the teapot";
  const uint32_t teapot = media_labels.rbegin()->first;
  std::printf(
      "shot frame 4: %d actor pixels, %d media pixels, %d teapot pixels, %d ball pixels, %d "
      "shadowed\n",
      actor, media, media_labels[teapot], ball, shaded);
  EXPECT_GT(actor, 500) << "the pasted figure and its clone";
  EXPECT_GT(media, 500);
  EXPECT_GT(media_labels[teapot], 100);
  EXPECT_LE(ball, media_labels[teapot] / 50)
      << "the ball is cut out (a few boundary samples at most)";
  EXPECT_GT(shaded, 100) << "the inserted objects' shadows on the lounge floor";
  // Its texture shows: blue bands and dots on white porcelain (linear blue channel).
  int blue = 0, white = 0;
  const auto red = exr_channel(d / "out/shot-0004.exr", "R");
  for (size_t i = 0; i < id.size(); ++i) {
    if (static_cast<uint32_t>(id[i]) != teapot) continue;
    blue += rgb[i] > 2.5f * red[i] + 0.05f;
    white += red[i] > 0.5f && rgb[i] > 0.5f;
  }
  std::printf("teapot: %d blue, %d white pixels\n", blue, white);
  EXPECT_GT(blue, media_labels[teapot] / 10);
  EXPECT_GT(white, media_labels[teapot] / 5);
  // It follows the ball's path (follow: the cut ball's per-frame centroid). The teapot
  // spins about its body's axis, which its lid marks (the samples above its spout's tip,
  // 0.75 of its 0.4 m height): that axis moves as the ball's centroid does, in the
  // version before the ball was deleted, to 1 cm; and the ball's centroid moves as the
  // ball does (x = -1 + 0.8 t, 0.2, -0.8) to 15 % (only its cameras' side is seen), the
  // axis staying within 0.25 m of the ball's centre.
  std::unique_ptr<Store> st;
  ASSERT_TRUE(Store::open(Env::posix(), lounge.store, OpenMode::kReadOnly, 1 << 24, &st).is_ok());
  std::unique_ptr<Store> before_delete;
  ASSERT_TRUE(Store::open_version(Env::posix(), lounge.store, st->summary().viewing - 1, 1 << 24,
                                  &before_delete)
                  .is_ok());
  std::map<int64_t, Eigen::Vector3d> ball_path;
  ASSERT_TRUE(selection_centroids(*before_delete, "ball", &ball_path).is_ok());
  ASSERT_EQ(ball_path.size(), 8u);
  uint32_t mask = 0;
  ASSERT_TRUE(selection_mask(*st, "teapot", &mask).is_ok());
  std::map<int64_t, std::vector<Eigen::Vector3d>> samples;
  for (const TileKey& k : st->tile_keys()) {
    TileCache::Handle h;
    ASSERT_TRUE(st->read_tile(k, &h).is_ok());
    for (const Hypersurfel& x : h.tile().surfels) {
      if (x.selection & mask)
        samples[st->options().grid.frame_of_time(x.t)].emplace_back(x.position[0], x.position[1],
                                                                    x.position[2]);
    }
  }
  // Frames 0-12: the clone's time shift made 8-12, where the ball has gone and the
  // teapot stays where the ball was last.
  ASSERT_EQ(samples.size(), 13u);
  double worst_place = 0, worst_follow = 0, sf = 0, sx = 0, sff = 0, sfx = 0;
  Eigen::Vector3d axis0 = Eigen::Vector3d::Zero();
  for (const auto& [frame, pts] : samples) {
    double base = 1e9;
    for (const auto& p : pts) base = std::min(base, p.y());
    Eigen::Vector3d axis = Eigen::Vector3d::Zero();
    int n = 0;
    for (const auto& p : pts) {
      if (p.y() > base + 0.75 * 0.89 * 0.45) axis += p, ++n;
    }
    ASSERT_GT(n, 10) << frame;
    axis /= n;
    if (frame == 0) axis0 = axis;
    const int64_t f = std::min<int64_t>(frame, 7);
    worst_place = std::max(
        worst_place, Eigen::Vector2d(axis.x() - (-1.0 + 0.8 * f / o.fps), axis.z() + 0.8).norm());
    const Eigen::Vector3d moved = axis - axis0, ball_moved = ball_path[f] - ball_path[0];
    worst_follow =
        std::max(worst_follow,
                 Eigen::Vector2d(moved.x() - ball_moved.x(), moved.z() - ball_moved.z()).norm());
    if (frame > 7) continue;
    sf += f, sx += ball_path[f].x(), sff += f * f, sfx += f * ball_path[f].x();
  }
  const double speed = (8 * sfx - sf * sx) / (8 * sff - sf * sf) * o.fps;
  std::printf(
      "teapot's axis: follows the cut ball's centroid to %.4f m, at most %.3f m from the ball's "
      "centre; the "
      "cut ball's centroid %.3f m/s along x (the ball 0.8)\n",
      worst_follow, worst_place, speed);
  EXPECT_LT(worst_follow, 0.01);
  EXPECT_NEAR(speed, 0.8, 0.12);
  EXPECT_LT(worst_place, 0.25);
}

}  // namespace
}  // namespace hv
