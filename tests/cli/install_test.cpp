// An installable build (docs/farm.md, "Installing on farm nodes"): `cmake --install`
// into a scratch prefix gives a tree whose hv, libraries and plugins find each other by
// RUNPATHs relative to themselves, and that hv runs the demo (at a tiny size) with the
// build tree hidden from it (a private tmpfs over it, unshare -rm) and no LD_LIBRARY_PATH.
#include <gtest/gtest.h>

#include <filesystem>

#include "tests/support/test_support.h"

namespace hv {
namespace {

namespace fs = std::filesystem;

TEST(Install, TheInstalledTreeRunsWithTheBuildTreeOutOfSight) {
  test::ScratchDir d("install");
  const std::string prefix = d / "prefix";
  test::RunResult r =
      test::run_command("cmake --install '" HV_BUILD_DIR "' --prefix '" + prefix + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ASSERT_TRUE(fs::exists(prefix + "/bin/hv"));
  ASSERT_TRUE(fs::exists(prefix + "/lib/hv/hv_image_oiio.so"));
  ASSERT_TRUE(fs::exists(prefix + "/lib/hv/hv_vdb.so"));
  // Every RUNPATH is relative ($ORIGIN); none names the build tree.
  for (const auto& e : fs::recursive_directory_iterator(prefix)) {
    const std::string f = e.path().string();
    if (!e.is_regular_file() ||
        (f.find("/bin/") == std::string::npos && f.find(".so") == std::string::npos))
      continue;
    const test::RunResult dyn =
        test::run_command("readelf -d '" + f + "' | grep -E 'RUNPATH|RPATH'");
    EXPECT_EQ(dyn.output.find(HV_BUILD_DIR), std::string::npos) << f << ": " << dyn.output;
    if (!dyn.output.empty()) {
      EXPECT_NE(dyn.output.find("$ORIGIN"), std::string::npos) << f << ": " << dyn.output;
    }
  }
  // The demo, then a VDB export of its store (the OpenVDB plugin, lib/hv/hv_vdb.so).
  test::write_text(d / "vdb.toml",
                   "[job]\nstore = \"" + d / "demo/store" +
                       "\"\n\n[[step]]\nop = \"ops.slice\"\n\n"
                       "[[step]]\nop = \"export.points\"\nformat = \"vdb\"\noutput = \"" +
                       d / "vdb" + "/f-{frame}.vdb\"\n");
  const std::string demo = prefix + "/bin/hv demo --dir '" + d / "demo" +
                           "' --frames 6 --width 160 --height 120 && " + prefix +
                           "/bin/hv run -q '" + d / "vdb.toml" + "'";
  if (test::run_command("unshare -rm true").exit_code != 0) {
    GTEST_SKIP() << "unshare -rm is not allowed here: the build tree cannot be hidden";
  }
  r = test::run_command(
      "env -u LD_LIBRARY_PATH -u HV_PLUGIN_DIR unshare -rm sh -c \"mount -t tmpfs none "
      "'" HV_BUILD_DIR "' || exit 97; " +
      demo + "\"");
  if (r.exit_code == 97)
    GTEST_SKIP() << "cannot mount a tmpfs in a user namespace here: " << r.output;
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::exists(d / "demo/renders/spacetime-slice.png")) << r.output;
  EXPECT_TRUE(fs::exists(d / "demo/renders/points")) << r.output;
  // The VDB plugin it loaded was the installed one (the build tree's was out of sight).
  EXPECT_TRUE(fs::exists(d / "vdb/f-1.vdb")) << r.output;
}

}  // namespace
}  // namespace hv
