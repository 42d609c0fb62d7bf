// hv capture import-msr through the binary: the manifest names its images relative to
// its own folder, so the capture moves as a whole.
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
  test::RunResult r = test::run_hv("capture import-msr " + d / "farm/calib.txt" + " -o " + d / "farm/bd.toml");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string toml = test::read_text(d / "farm/bd.toml");
  EXPECT_NE(toml.find("colour = \"cam0/color-cam0-f{frame:03}.jpg\""), std::string::npos) << toml;
  EXPECT_EQ(toml.find("\"/"), std::string::npos) << "no absolute path: " << toml;
  fs::rename(d / "farm", d / "moved");
  r = test::run_hv("ingest -q " + d / "moved/bd.toml" + " " + d / "bd.hv");
  EXPECT_EQ(r.exit_code, 0) << r.output;
}

}  // namespace
}  // namespace hv
