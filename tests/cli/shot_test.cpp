// The compositing shot of docs/examples (select-figure.toml, then shot.toml) at small
// size: the room's figure cut out by graph cut, pasted into the lounge with a clone, a
// poster and a video on the walls, shadows and a camera path. Every frame is written,
// and the frames show the actor, the poster and the shadows the job asks for.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "ops/media.h"
#include "tests/support/synth_store.h"
#include "tests/support/test_support.h"

namespace hv {
namespace {

namespace OIIO = OIIO_NAMESPACE;

void solid_png(const std::string& path, int w, int h, uint8_t r, uint8_t g, uint8_t b) {
  std::vector<uint8_t> px(3 * static_cast<size_t>(w) * h);
  for (size_t i = 0; i < px.size(); i += 3) px[i] = r, px[i + 1] = g, px[i + 2] = b;
  auto out = OIIO::ImageOutput::create(path);
  ASSERT_TRUE(out && out->open(path, OIIO::ImageSpec(w, h, 3, OIIO::TypeDesc::UINT8)));
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, px.data()));
  out->close();
}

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
  test::RunResult r = test::run_hv("run -q " + examples + "/select-figure.toml --set store=" + room.store);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  solid_png(d / "poster.png", 40, 30, 250, 200, 20);
  std::filesystem::create_directories(d / "clip");
  for (int k = 0; k < 3; ++k) solid_png(d / ("clip/v-" + std::to_string(k) + ".png"), 32, 18, 20, 60 + 80 * k, 230);
  r = test::run_hv("run -q " + examples + "/shot.toml --set room=" + room.store + " --set store=" + lounge.store +
                   " --set poster=" + d / "poster.png" + " --set video=" + d / "clip/v-{frame}.png" +
                   " --set out=" + d / "out");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // hv log: the paste, the clone and the two media steps, in order.
  r = test::run_hv("log --json " + lounge.store);
  const auto log = nlohmann::json::parse(r.output);
  std::vector<std::string> ops;
  for (const auto& v : log) {
    if (v.at("note").is_object()) ops.push_back(v.at("note").value("op", ""));
  }
  EXPECT_EQ(ops, (std::vector<std::string>{"edit.paste", "edit.clone", "composite.image", "composite.video"}));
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
  int actor = 0, media = 0, shaded = 0;
  std::set<uint32_t> media_labels;
  for (size_t i = 0; i < id.size(); ++i) {
    const uint32_t l = static_cast<uint32_t>(id[i]);
    actor += l == kSynthFigure;
    if (l >= kMediaLabelBase) ++media, media_labels.insert(l);
    shaded += shadow[i] > 0.1f;
  }
  std::printf("shot frame 4: %d actor pixels, %d media pixels (%zu objects), %d shadowed pixels\n", actor, media,
              media_labels.size(), shaded);
  EXPECT_GT(actor, 500) << "the pasted figure and its clone";
  EXPECT_EQ(media_labels.size(), 2u) << "the poster and the screen";
  EXPECT_GT(media, 500);
  EXPECT_GT(shaded, 100) << "the figures' shadows on the lounge floor";
}

}  // namespace
}  // namespace hv
