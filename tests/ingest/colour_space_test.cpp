// Colour spaces of capture images (docs/format/capture.md, "Colour"): a float EXR plate
// holds linear light and is encoded with the sRGB curve, so the same footage as linear
// float EXRs gives the same sample colours as its sRGB PNGs; colour_space = "srgb" on
// those EXRs takes their values as encoded (the old, silent behaviour: darker), and
// "linear" on 8-bit files decodes them as linear-light levels.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <cmath>

#include "ingest/capture.h"
#include "ingest/frame_images.h"
#include "ingest/synth/synth.h"
#include "store/colour.h"
#include "tests/support/test_support.h"

namespace hv {
namespace {

namespace OIIO = OIIO_NAMESPACE;

double mean_level(const FrameImages& im) {
  double s = 0;
  for (uint8_t v : im.rgb) s += v;
  return s / im.rgb.size();
}

TEST(ColourSpace, LinearExrPlatesGiveTheColoursOfTheirSrgbPngs) {
  test::ScratchDir d("colourspace");
  SynthOptions o;
  o.cameras = 1;
  o.width = 64;
  o.height = 48;
  o.frames = 1;
  Capture cap;
  ASSERT_TRUE(synthesise(o, d / "cap", &cap).is_ok());
  // The PNG as linear float EXR beside it.
  const std::string png = cap.resolve(cap.cameras[0].colour, 0);
  auto in = OIIO::ImageInput::open(png);
  ASSERT_TRUE(in);
  std::vector<uint8_t> px(64 * 48 * 3);
  ASSERT_TRUE(in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, px.data()));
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
  std::printf("mean level: PNG %.1f, linear EXR %.1f, the EXR taken as sRGB %.1f, the PNG taken as linear %.1f\n",
              mean_level(from_png), mean_level(from_exr), mean_level(exr_as_srgb), mean_level(png_as_linear));
  EXPECT_LT(mean_level(exr_as_srgb), 0.7 * mean_level(from_png)) << "linear values shown as if encoded: darker";
  EXPECT_GT(mean_level(png_as_linear), 1.2 * mean_level(from_png)) << "encoded values taken as linear: brighter";

  // The key round-trips through the manifest writer, and a wrong value is named.
  ASSERT_TRUE(save_capture(c2, d / "c2.toml").is_ok());
  Capture back;
  ASSERT_TRUE(load_capture(d / "c2.toml", &back).is_ok());
  EXPECT_EQ(back.cameras[0].colour_space, ColourSpace::kSrgb);
  std::string text = test::read_text(d / "c2.toml");
  text.replace(text.find("colour_space = \"srgb\""), 21, "colour_space = \"rec709\"");
  test::write_text(d / "c3.toml", text);
  const Status s = load_capture(d / "c3.toml", &back);
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("colour_space' must be \"auto\", \"srgb\" or \"linear\""), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("c3.toml:"), std::string::npos) << s.message();
}

}  // namespace
}  // namespace hv
