// Per-camera colour balance (ingest/colour_balance.h): recovering known exposure
// differences between synthetic cameras, applying the balance at ingest, the manifest
// keys and their errors, and the figure on real footage (MSR Breakdancers).
#include <gtest/gtest.h>

#include <cmath>

#include "ingest/ingest.h"
#include "ingest/synth/synth.h"
#include "store/colour.h"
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
      EXPECT_LT(std::abs(r.cameras[i].offset[ch]), 0.01) << r.cameras[i].camera << " channel " << ch;
    }
  }
  std::printf("[ figures  ] exposures 0.85..1.15: gains %.4f %.4f %.4f %.4f (green); paired samples %.2f -> %.2f "
              "levels RMS over %llu pairs\n",
              r.cameras[0].gain[1], r.cameras[1].gain[1], r.cameras[2].gain[1], r.cameras[3].gain[1], r.rms_before,
              r.rms_after, static_cast<unsigned long long>(r.pairs));
  EXPECT_LT(r.rms_after, 0.6 * r.rms_before);

  // Applied as ingest reads the frames: estimated again on the balanced capture, the
  // cameras need nothing more.
  set_colour_balance(r, &cap);
  ColourBalanceReport again;
  ASSERT_TRUE(estimate_colour_balance(cap, ColourBalanceOptions{}, &again).is_ok());
  std::printf("[ figures  ] balanced: gains again %.4f %.4f %.4f %.4f; paired samples %.2f levels RMS\n",
              again.cameras[0].gain[1], again.cameras[1].gain[1], again.cameras[2].gain[1], again.cameras[3].gain[1],
              again.rms_before);
  for (const CameraBalance& c : again.cameras) {
    for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(c.gain[ch], 1.0, 0.01) << c.camera << " channel " << ch;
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
  EXPECT_NE(back.fingerprint(), before) << "a balance changes what ingest makes, so the fingerprint";

  std::string text = test::read_text(cap.path);
  const size_t at = text.find("colour_gain = [1.25");
  ASSERT_NE(at, std::string::npos) << text;
  const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + at, '\n'));
  text.replace(at, 19, "colour_gain = [0.0");
  test::write_text(cap.path, text);
  const Status s = load_capture(cap.path, &back);
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find(cap.path + ":" + std::to_string(line) + ":"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("colour_gain"), std::string::npos) << s.message();
}

TEST(ColourBalance, RealFootageCamerasAgreeBetterBalanced) {
  Capture cap;
  MsrImportOptions mo;
  mo.calib_path = test::shared_data() + "/msr_breakdancers_2cam/calibParams-breakdancers-cam0-cam1.txt";
  ASSERT_TRUE(import_msr(mo, &cap).is_ok());
  ColourBalanceReport r;
  ASSERT_TRUE(estimate_colour_balance(cap, ColourBalanceOptions{}, &r).is_ok());
  std::printf("[ figures  ] MSR Breakdancers: gains cam0 %.4f %.4f %.4f, cam1 %.4f %.4f %.4f; offsets cam0 %+.4f "
              "%+.4f %+.4f; paired samples %.2f -> %.2f levels RMS over %llu pairs (%.1f s)\n",
              r.cameras[0].gain[0], r.cameras[0].gain[1], r.cameras[0].gain[2], r.cameras[1].gain[0],
              r.cameras[1].gain[1], r.cameras[1].gain[2], r.cameras[0].offset[0], r.cameras[0].offset[1],
              r.cameras[0].offset[2], r.rms_before, r.rms_after, static_cast<unsigned long long>(r.pairs), r.seconds);
  EXPECT_GT(r.pairs, 10000u);
  EXPECT_LT(r.rms_after, r.rms_before);
}

}  // namespace
}  // namespace hv
