// Per-camera colour balance (ingest/colour_balance.h): recovering known exposure
// differences between synthetic cameras, applying the balance at ingest, the manifest
// keys and their errors, and the figure on real footage (MSR Breakdancers).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "ingest/ingest.h"
#include "ingest/synth/synth.h"
#include "store/image/image_file.h"
#include "store/model/colour.h"
#include "tests/support/synth_store.h"
#include "tests/support/test_support.h"

namespace hv {
namespace {

TEST(ColourBalance, RecoversTheCamerasExposureDifferences) {
  test::ScratchDir d("balance");
  SynthOptions o = test::synth_options(4, 160, 120, 1);
  o.exposure_spread = 0.15;  // exposures 0.85, 0.95, 1.05, 1.15
  Capture cap;
  ASSERT_TRUE(synthesise(o, d / "cap", &cap).is_ok());
  ColourBalanceReport r;
  ASSERT_TRUE(estimate_colour_balance(cap, ColourBalanceOptions{}, &r).is_ok());
  // The balanced colour of camera i is gain_i * exposure_i * albedo: every camera's
  // gain_i * exposure_i should be the same number, per channel.
  for (int ch = 0; ch < 3; ++ch) {
    double mean = 0;
    for (int i = 0; i < 4; ++i) mean += r.cameras[i].gain[ch] * (1 + 0.15 * (2.0 * i / 3 - 1)) / 4;
    for (int i = 0; i < 4; ++i) {
      const double k = r.cameras[i].gain[ch] * (1 + 0.15 * (2.0 * i / 3 - 1));
      EXPECT_NEAR(k / mean, 1.0, 0.015) << r.cameras[i].camera << " channel " << ch;
      EXPECT_LT(std::abs(r.cameras[i].offset[ch]), 0.01)
          << r.cameras[i].camera << " channel " << ch;
    }
  }
  std::printf(
      "[ figures  ] exposures 0.85..1.15: gains %.4f %.4f %.4f %.4f (green); paired samples %.2f "
      "-> %.2f "
      "levels RMS over %llu pairs\n",
      r.cameras[0].gain[1], r.cameras[1].gain[1], r.cameras[2].gain[1], r.cameras[3].gain[1],
      r.rms_before, r.rms_after, static_cast<unsigned long long>(r.pairs));
  EXPECT_LT(r.rms_after, 0.6 * r.rms_before);

  // Applied as ingest reads the frames: estimated again on the balanced capture, the
  // cameras need nothing more.
  set_colour_balance(r, &cap);
  ColourBalanceReport again;
  ASSERT_TRUE(estimate_colour_balance(cap, ColourBalanceOptions{}, &again).is_ok());
  std::printf(
      "[ figures  ] balanced: gains again %.4f %.4f %.4f %.4f; paired samples %.2f levels RMS\n",
      again.cameras[0].gain[1], again.cameras[1].gain[1], again.cameras[2].gain[1],
      again.cameras[3].gain[1], again.rms_before);
  for (const CameraBalance& c : again.cameras) {
    for (int ch = 0; ch < 3; ++ch)
      EXPECT_NEAR(c.gain[ch], 1.0, 0.01) << c.camera << " channel " << ch;
  }
  EXPECT_LT(again.rms_before, 0.6 * r.rms_before);
  FrameImages f0;
  ASSERT_TRUE(load_camera_frame(cap, 0, 0, &f0).is_ok());

  // No balance: the frame is untouched, bit for bit.
  Capture plain;
  ASSERT_TRUE(load_capture(cap.path, &plain).is_ok());
  FrameImages p0 = f0;
  apply_colour_balance(plain.cameras[0], &p0);
  EXPECT_EQ(p0.rgb, f0.rgb);
}

// A colour balance is applied at the file's own precision: a 16-bit PNG plate and a float
// EXR plate of a dark ramp, with a gain of 1.7, give exactly the levels of the balance
// computed from the 16-bit (float) values, where the 8-bit quantisation first would be off.
TEST(ColourBalance, SixteenBitAndFloatPlatesAreBalancedAtTheirOwnPrecision) {
  test::ScratchDir d("balance-16");
  Capture cap;
  ASSERT_TRUE(synthesise(test::synth_options(1, 64, 48, 1), d / "cap", &cap).is_ok());
  const int n = 64 * 48;
  std::vector<uint16_t> v16(3 * n);
  std::vector<float> vf(3 * n);
  for (int i = 0; i < 3 * n; ++i) {
    v16[i] = static_cast<uint16_t>(
        (i * 7) % 16384);  // the darkest quarter of the range, where 8 bits are coarse
    vf[i] = srgb_decode(v16[i] / 65535.0f);  // the same colour as linear light
  }
  ImageWriteSpec spec;
  spec.width = 64;
  spec.height = 48;
  spec.channels = 3;
  spec.type = PixelType::kUInt16;
  ASSERT_TRUE(write_image_file(d / "cap/plate16.png", spec, v16.data()).is_ok());
  spec.type = PixelType::kFloat;
  ASSERT_TRUE(write_image_file(d / "cap/platef.exr", spec, vf.data()).is_ok());
  const double gain = 1.7;
  for (const char* plate : {"plate16.png", "platef.exr"}) {
    Capture c = cap;
    c.cameras[0].colour = plate;
    c.cameras[0].colour_gain = {gain, gain, gain};
    FrameImages im;
    ASSERT_TRUE(load_camera_frame(c, 0, 0, &im).is_ok());
    apply_colour_balance(c.cameras[0], &im);
    EXPECT_TRUE(im.linear.empty()) << "freed once applied";
    int wrong = 0, wrong_8bit = 0, worst_8bit = 0;
    for (int i = 0; i < 3 * n; ++i) {
      const uint8_t want =
          linear_to_srgb8(static_cast<float>(gain * srgb_decode(v16[i] / 65535.0f)));
      const uint8_t via8 = linear_to_srgb8(static_cast<float>(
          gain * srgb_to_linear(static_cast<uint8_t>((v16[i] * 255u + 32767u) / 65535u))));
      wrong += im.rgb[i] != want;
      wrong_8bit += via8 != want;
      worst_8bit = std::max(worst_8bit, std::abs(int(via8) - int(want)));
    }
    std::printf(
        "[ figures  ] %s, gain %.1f: %d of %d levels differ from the full-precision balance "
        "(through 8 bits "
        "first: %d, up to %d levels)\n",
        plate, gain, wrong, 3 * n, wrong_8bit, worst_8bit);
    EXPECT_LE(wrong, 3 * n / 1000) << plate;  // float rounding at level boundaries alone
    EXPECT_GT(wrong_8bit, 3 * n / 10) << "the test's ramp must be one where 8 bits first lose";
  }
}

TEST(ColourBalance, ManifestKeysRoundTripAndBadValuesNameTheirLine) {
  test::ScratchDir d("balance-keys");
  const SynthOptions o = test::synth_options(2, 32, 24, 1);
  Capture cap;
  ASSERT_TRUE(synthesise(o, d / "cap", &cap).is_ok());
  const std::string before = cap.fingerprint();
  cap.cameras[1].colour_gain = {1.25, 1.0, 0.875};
  cap.cameras[1].colour_offset = {0.0, -0.0078125, 0.01};
  ASSERT_TRUE(save_capture(cap, cap.path).is_ok());
  Capture back;
  ASSERT_TRUE(load_capture(cap.path, &back).is_ok());
  EXPECT_EQ(back.cameras[1].colour_gain, cap.cameras[1].colour_gain);
  EXPECT_EQ(back.cameras[1].colour_offset, cap.cameras[1].colour_offset);
  EXPECT_FALSE(back.cameras[0].has_colour_balance());
  EXPECT_NE(back.fingerprint(), before)
      << "a balance changes what ingest makes, so the fingerprint";

  std::string text = test::read_text(cap.path);
  const size_t at = text.find("colour_gain = [1.25");
  ASSERT_NE(at, std::string::npos) << text;
  const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + at, '\n'));
  text.replace(at, 19, "colour_gain = [0.0");
  test::write_text(cap.path, text);
  const Status s = load_capture(cap.path, &back);
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find(cap.path + ":" + std::to_string(line) + ":"), std::string::npos)
      << s.message();
  EXPECT_NE(s.message().find("colour_gain"), std::string::npos) << s.message();
}

TEST(ColourBalance, RealFootageCamerasAgreeBetterBalanced) {
  Capture cap;
  MsrImportOptions mo;
  mo.calib_path =
      test::shared_data() + "/msr_breakdancers_2cam/calibParams-breakdancers-cam0-cam1.txt";
  ASSERT_TRUE(import_msr(mo, &cap).is_ok());
  ColourBalanceReport r;
  ASSERT_TRUE(estimate_colour_balance(cap, ColourBalanceOptions{}, &r).is_ok());
  std::printf(
      "[ figures  ] MSR Breakdancers: gains cam0 %.4f %.4f %.4f, cam1 %.4f %.4f %.4f; offsets cam0 "
      "%+.4f "
      "%+.4f %+.4f; paired samples %.2f -> %.2f levels RMS over %llu pairs (%.1f s)\n",
      r.cameras[0].gain[0], r.cameras[0].gain[1], r.cameras[0].gain[2], r.cameras[1].gain[0],
      r.cameras[1].gain[1], r.cameras[1].gain[2], r.cameras[0].offset[0], r.cameras[0].offset[1],
      r.cameras[0].offset[2], r.rms_before, r.rms_after, static_cast<unsigned long long>(r.pairs),
      r.seconds);
  EXPECT_GT(r.pairs, 10000u);
  EXPECT_LT(r.rms_after, r.rms_before);
}

}  // namespace
}  // namespace hv
