// hv capture import-msr through the binary: the manifest names its images relative to
// its own folder, so the capture moves as a whole. hv capture balance through the binary:
// it writes the balance into the manifest (or elsewhere, with paths still right), ingest
// then makes other samples, and a bad reference is one error writing nothing.
#include <gtest/gtest.h>

#include <filesystem>

#include "tests/support/test_support.h"

namespace hv {
namespace {

namespace fs = std::filesystem;

TEST(CaptureCli, ImportMsrWritesRelativePathsAndTheCaptureMoves) {
  const std::string data = test::shared_data() + "/msr_breakdancers_2cam";
  if (!fs::exists(data)) GTEST_SKIP() << "no MSR sample at " << data;
  test::ScratchDir d("msrcli");
  fs::create_directories(d / "farm/cam0");
  fs::create_directories(d / "farm/cam1");
  for (const char* cam : {"cam0", "cam1"}) {  // a capture folder holding its images
    for (const auto& e : fs::directory_iterator(data + "/" + cam)) {
      if (e.path().filename().string().find("-f000.") != std::string::npos) {
        fs::copy(e.path(), d / ("farm/" + std::string(cam) + "/" + e.path().filename().string()));
      }
    }
  }
  fs::copy(data + "/calibParams-breakdancers-cam0-cam1.txt", d / "farm/calib.txt");
  test::RunResult r =
      test::run_hv("capture import-msr " + d / "farm/calib.txt" + " -o " + d / "farm/bd.toml");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string toml = test::read_text(d / "farm/bd.toml");
  EXPECT_NE(toml.find("colour = \"cam0/color-cam0-f{frame:03}.jpg\""), std::string::npos) << toml;
  EXPECT_EQ(toml.find("\"/"), std::string::npos) << "no absolute path: " << toml;
  fs::rename(d / "farm", d / "moved");
  r = test::run_hv("ingest -q " + d / "moved/bd.toml" + " " + d / "bd.hv");
  EXPECT_EQ(r.exit_code, 0) << r.output;
}

TEST(CaptureCli, BalanceWritesTheManifestAndIngestAppliesIt) {
  test::ScratchDir d("balancecli");
  test::RunResult r =
      test::run_hv("synth -q " + d / "cap" +
                   " --cameras 3 --width 96 --height 72 --frames 1 --exposure-spread 0.1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string cap = d / "cap/capture.toml";
  const std::string original = test::read_text(cap);
  // A reference that is no camera: one error naming it, the manifest untouched.
  r = test::run_hv("capture balance " + cap + " --reference cam7");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("reference camera 'cam7'"), std::string::npos) << r.output;
  EXPECT_EQ(test::read_text(cap), original);
  // --dry-run prints the balance and writes nothing.
  r = test::run_hv("capture balance " + cap + " --dry-run");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("levels RMS as captured"), std::string::npos) << r.output;
  EXPECT_EQ(test::read_text(cap), original);
  // Into another folder: the image patterns still find the frames.
  fs::create_directories(d / "elsewhere");
  r = test::run_hv("capture balance " + cap + " -o " + d / "elsewhere/balanced.toml --json " +
                   d / "bal.json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string balanced = test::read_text(d / "elsewhere/balanced.toml");
  EXPECT_NE(balanced.find("colour_gain = ["), std::string::npos) << balanced;
  EXPECT_NE(test::read_text(d / "bal.json").find("\"rms_levels_after\""), std::string::npos);
  std::printf("%s", r.output.c_str());
  r = test::run_hv("ingest -q " + d / "elsewhere/balanced.toml " + d / "balanced-store");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::run_hv("ingest -q " + cap + " " + d / "plain-store");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(test::store_hypersurfels(d / "balanced-store"),
            test::store_hypersurfels(d / "plain-store"));
  EXPECT_NE(test::store_digest(d / "balanced-store"), test::store_digest(d / "plain-store"))
      << "the balance changed no colour";
}

}  // namespace
}  // namespace hv
