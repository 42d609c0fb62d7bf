// Colour spaces of capture images (docs/format/capture.md, "Colour"): a float EXR plate
// holds linear light and is encoded with the sRGB curve, so the same footage as linear
// float EXRs gives the same sample colours as its sRGB PNGs; colour_space = "srgb" on
// those EXRs takes their values as encoded (the old, silent behaviour: darker), and
// "linear" on 8-bit files decodes them as linear-light levels.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "ingest/capture.h"
#include "ingest/frame_images.h"
#include "ingest/synth/synth.h"
#include "store/model/colour.h"
#include "tests/support/synth_store.h"
#include "tests/support/test_support.h"

namespace hv {
namespace {

namespace OIIO = OIIO_NAMESPACE;

double mean_level(const FrameImages& im) {
  double s = 0;
  for (uint8_t v : im.rgb) s += v;
  return s / im.rgb.size();
}

// A one-camera 64 x 48 synthetic shot at d/cap, and its first colour PNG's pixels.
void tiny_shot(const test::ScratchDir& d, Capture* cap, std::vector<uint8_t>* px) {
  ASSERT_TRUE(synthesise(test::synth_options(1, 64, 48, 1), d / "cap", cap).is_ok());
  auto in = OIIO::ImageInput::open(cap->resolve(cap->cameras[0].colour, 0));
  ASSERT_TRUE(in);
  px->resize(64 * 48 * 3);
  ASSERT_TRUE(in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, px->data()));
}

TEST(ColourSpace, LinearExrPlatesGiveTheColoursOfTheirSrgbPngs) {
  test::ScratchDir d("colourspace");
  Capture cap;
  std::vector<uint8_t> px;
  ASSERT_NO_FATAL_FAILURE(tiny_shot(d, &cap, &px));
  // The PNG as linear float EXR beside it.
  std::vector<float> lin(px.size());
  for (size_t i = 0; i < px.size(); ++i) lin[i] = srgb_to_linear(px[i]);
  const std::string exr = d / "cap/plate-0.exr";
  auto out = OIIO::ImageOutput::create(exr);
  ASSERT_TRUE(out && out->open(exr, OIIO::ImageSpec(64, 48, 3, OIIO::TypeDesc::FLOAT)));
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, lin.data()));
  out->close();

  FrameImages from_png, from_exr, exr_as_srgb, png_as_linear;
  ASSERT_TRUE(load_camera_frame(cap, 0, 0, &from_png).is_ok());
  Capture c2 = cap;
  c2.cameras[0].colour = exr;
  ASSERT_TRUE(load_camera_frame(c2, 0, 0, &from_exr).is_ok());
  EXPECT_EQ(from_exr.rgb, from_png.rgb) << "auto: a float file is linear light";
  c2.cameras[0].colour_space = ColourSpace::kSrgb;
  ASSERT_TRUE(load_camera_frame(c2, 0, 0, &exr_as_srgb).is_ok());
  Capture c3 = cap;
  c3.cameras[0].colour_space = ColourSpace::kLinear;
  ASSERT_TRUE(load_camera_frame(c3, 0, 0, &png_as_linear).is_ok());
  std::printf(
      "mean level: PNG %.1f, linear EXR %.1f, the EXR taken as sRGB %.1f, the PNG taken as linear "
      "%.1f\n",
      mean_level(from_png), mean_level(from_exr), mean_level(exr_as_srgb),
      mean_level(png_as_linear));
  EXPECT_LT(mean_level(exr_as_srgb), 0.7 * mean_level(from_png))
      << "linear values shown as if encoded: darker";
  EXPECT_GT(mean_level(png_as_linear), 1.2 * mean_level(from_png))
      << "encoded values taken as linear: brighter";

  // The key round-trips through the manifest writer, and a wrong value is named.
  ASSERT_TRUE(save_capture(c2, d / "c2.toml").is_ok());
  Capture back;
  ASSERT_TRUE(load_capture(d / "c2.toml", &back).is_ok());
  EXPECT_EQ(back.cameras[0].colour_space, ColourSpace::kSrgb);
  std::string text = test::read_text(d / "c2.toml");
  text.replace(text.find("colour_space = \"srgb\""), 21, "colour_space = \"\"");
  test::write_text(d / "c3.toml", text);
  const Status s = load_capture(d / "c3.toml", &back);
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("colour_space' must be \"auto\", \"srgb\", \"linear\" or a colour "
                             "space of the OpenColorIO config"),
            std::string::npos)
      << s.message();
  EXPECT_NE(s.message().find("c3.toml:"), std::string::npos) << s.message();
}

// A small OpenColorIO config: linear Rec.709 (the samples' space, its scene_linear role),
// a pure 2.2 gamma, ACEScg primaries and the sRGB curve.
const std::string kConfig =
    test::ocio_config({{"Raw", "lin_rec709"}},
                      {{"gamma22", "to_scene_reference: !<ExponentTransform> {value: 2.2}"},
                       {"acescg",
                        "from_scene_reference: !<MatrixTransform> {matrix: [0.613097, 0.339523, "
                        "0.047379, 0, 0.070194, "
                        "0.916354, 0.013452, 0, 0.020616, 0.109570, 0.869815, 0, 0, 0, 0, 1]}"},
                       {"srgb_texture", test::kOcioSrgbCurve}});

void write_exr(const std::string& path, const std::vector<float>& rgb, int w, int h) {
  auto out = OIIO::ImageOutput::create(path);
  ASSERT_TRUE(out && out->open(path, OIIO::ImageSpec(w, h, 3, OIIO::TypeDesc::FLOAT)));
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, rgb.data()));
  out->close();
}

int max_level_difference(const FrameImages& a, const FrameImages& b) {
  int worst = 255;
  if (a.rgb.size() != b.rgb.size()) return worst;
  worst = 0;
  for (size_t i = 0; i < a.rgb.size(); ++i)
    worst = std::max(worst, std::abs(int(a.rgb[i]) - int(b.rgb[i])));
  return worst;
}

// The same shot as plates in three OpenColorIO colour spaces (a 2.2 gamma EXR, an
// ACEScg EXR, the sRGB PNG named by the config's own sRGB space) gives the PNG's sample
// colours within a level; so does OIIO's built-in "sRGB" without any config. Unknown
// spaces and unreadable configs are named with the manifest's line.
TEST(ColourSpace, OpenColorIoPlatesGiveTheColoursOfTheirSrgbPngs) {
  test::ScratchDir d("colourspace-ocio");
  Capture cap;
  std::vector<uint8_t> px;
  ASSERT_NO_FATAL_FAILURE(tiny_shot(d, &cap, &px));
  std::vector<float> gamma(px.size()), aces(px.size());
  const double m[3][3] = {{0.613097, 0.339523, 0.047379},
                          {0.070194, 0.916354, 0.013452},
                          {0.020616, 0.109570, 0.869815}};
  for (size_t p = 0; p < px.size() / 3; ++p) {
    double lin[3];
    for (int c = 0; c < 3; ++c) lin[c] = srgb_to_linear(px[3 * p + c]);
    for (int c = 0; c < 3; ++c) {
      gamma[3 * p + c] = static_cast<float>(std::pow(lin[c], 1 / 2.2));
      aces[3 * p + c] = static_cast<float>(m[c][0] * lin[0] + m[c][1] * lin[1] + m[c][2] * lin[2]);
    }
  }
  write_exr(d / "cap/gamma22.exr", gamma, 64, 48);
  write_exr(d / "cap/acescg.exr", aces, 64, 48);
  test::write_text(d / "cap/config.ocio", kConfig);

  FrameImages from_png;
  ASSERT_TRUE(load_camera_frame(cap, 0, 0, &from_png).is_ok());
  Capture c = cap;
  c.ocio_config = "config.ocio";  // relative to the manifest's folder
  struct Plate {
    const char* file;
    const char* space;
  } plates[] = {{"gamma22.exr", "gamma22"}, {"acescg.exr", "acescg"}, {nullptr, "srgb_texture"}};
  for (const Plate& p : plates) {
    c.cameras[0].colour = p.file ? d / (std::string("cap/") + p.file) : cap.cameras[0].colour;
    c.cameras[0].colour_space = ColourSpace::kOcio;
    c.cameras[0].ocio_space = p.space;
    FrameImages got;
    const Status s = load_camera_frame(c, 0, 0, &got);
    ASSERT_TRUE(s.is_ok()) << s.message();
    ASSERT_TRUE(check_capture_files(c, 0, 0).is_ok());
    const int diff = max_level_difference(got, from_png);
    std::printf(
        "[ figures  ] %s plate read as OpenColorIO '%s': at most %d level(s) from the sRGB PNG's "
        "samples\n",
        p.file ? p.file : "the PNG", p.space, diff);
    EXPECT_LE(diff, 1) << p.space;
  }
  // Without a config (and without $OCIO) OIIO's built-in names serve.
  unsetenv("OCIO");
  Capture b = cap;
  b.cameras[0].colour_space = ColourSpace::kOcio;
  b.cameras[0].ocio_space = "sRGB";
  FrameImages builtin;
  const Status sb = load_camera_frame(b, 0, 0, &builtin);
  ASSERT_TRUE(sb.is_ok()) << sb.message();
  EXPECT_LE(max_level_difference(builtin, from_png), 1);

  // The keys round-trip, and a space the config lacks is named with its line.
  c.cameras[0].ocio_space = "gamma22";
  c.cameras[0].colour = "gamma22.exr";
  ASSERT_TRUE(save_capture(c, d / "cap/ocio.toml").is_ok());
  Capture back;
  ASSERT_TRUE(load_capture(d / "cap/ocio.toml", &back).is_ok());
  EXPECT_EQ(back.ocio_config, "config.ocio");
  EXPECT_EQ(back.cameras[0].colour_space, ColourSpace::kOcio);
  EXPECT_EQ(back.cameras[0].ocio_space, "gamma22");
  std::string text = test::read_text(d / "cap/ocio.toml");
  text.replace(text.find("colour_space = \"gamma22\""), 24, "colour_space = \"ACEScct\"");
  test::write_text(d / "cap/bad-space.toml", text);
  ASSERT_TRUE(load_capture(d / "cap/bad-space.toml", &back).is_ok());
  Status s = check_capture_files(back, 0, 0);
  ASSERT_FALSE(s.is_ok());
  std::printf("unknown space: %s\n", s.message().c_str());
  EXPECT_NE(s.message().find("bad-space.toml:"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("ACEScct"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("gamma22, acescg"), std::string::npos)
      << "the config's spaces are listed: " << s.message();
  FrameImages none;
  EXPECT_FALSE(load_camera_frame(back, 0, 0, &none).is_ok());

  text = test::read_text(d / "cap/ocio.toml");
  text.replace(text.find("ocio_config = \"config.ocio\""), 27, "ocio_config = \"missing.ocio\"");
  test::write_text(d / "cap/bad-config.toml", text);
  ASSERT_TRUE(load_capture(d / "cap/bad-config.toml", &back).is_ok());
  s = check_capture_files(back, 0, 0);
  ASSERT_FALSE(s.is_ok());
  std::printf("missing config: %s\n", s.message().c_str());
  EXPECT_NE(s.message().find("bad-config.toml:"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("missing.ocio"), std::string::npos) << s.message();

  // A config without a scene_linear role needs ocio_working_space.
  std::string no_role = kConfig;
  no_role.erase(no_role.find("  scene_linear: lin_rec709\n"), 27);
  test::write_text(d / "cap/norole.ocio", no_role);
  c.ocio_config = "norole.ocio";
  s = load_camera_frame(c, 0, 0, &none);
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("ocio_working_space"), std::string::npos) << s.message();
  c.ocio_working_space = "lin_rec709";
  FrameImages named;
  s = load_camera_frame(c, 0, 0, &named);
  ASSERT_TRUE(s.is_ok()) << s.message();
  EXPECT_LE(max_level_difference(named, from_png), 1);
}

}  // namespace
}  // namespace hv
