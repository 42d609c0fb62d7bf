// The plugins (store/base/plugin.h): commands that touch no image or VDB never load OpenImageIO
// or OpenVDB, nor do hv synth, an ingest of PNG and EXR footage and a render job; a step
// that needs OIIO (an OpenColorIO display) loads the image plugin, and a missing plugin is
// one error naming it and where it was looked for.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <set>
#include <sstream>

#include "tests/support/test_support.h"

namespace hv::test {
namespace {

// The shared objects the dynamic loader opened for a run (LD_DEBUG=files), one a line.
std::string loaded_files(const std::string& hv_args) {
  const RunResult r = run_command("LD_DEBUG=files " + std::string(HV_BINARY) + " " + hv_args);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  std::set<std::string> names;
  std::istringstream in(r.output);
  for (std::string line; std::getline(in, line);) {
    const size_t at = line.find("file=");
    if (at != std::string::npos) names.insert(line.substr(at + 5, line.find(' ', at) - at - 5));
  }
  std::string files;
  for (const std::string& n : names) files += n + "\n";
  return files;
}

// A render job whose PNG frames go through an OpenColorIO display: the one step here that
// needs the image plugin (OIIO's ColorConfig).
std::string display_job(const ScratchDir& dir) {
  write_text(dir / "c.ocio", ocio_config({{"Raw", "lin_rec709"}}, {}));
  return "[job]\nstore = \"" + dir / "store" +
         "\"\n\n[[step]]\nop = \"ops.slice\"\n\n[[step]]\nop = \"render.splat\"\n"
         "camera = \"cam0\"\nexr = false\ndisplay = \"sRGB\"\nocio_config = \"" +
         dir / "c.ocio" + "\"\noutput = \"" + dir / "d-{frame}" + "\"\n";
}

TEST(Plugins, CommandsWithoutImagesLoadNeitherOpenImageIONorOpenVDB) {
  ScratchDir dir("plugins");
  // PNG and EXR footage is written and decoded by hv's own codecs (store/image/image_direct.h),
  // rendered PNG frames encoded with libpng directly: none of these loads OIIO.
  const std::string synth =
      loaded_files("synth " + dir / "capture" + " --cameras 1 --width 32 --height 24 --frames 2");
  const std::string ingest =
      loaded_files("ingest -q " + dir / "capture/capture.toml " + dir / "store");
  write_text(dir / "render.toml",
             "[job]\nstore = \"" + dir / "store" +
                 "\"\n\n[[step]]\nop = \"ops.slice\"\n\n"
                 "[[step]]\nop = \"render.splat\"\ncamera = \"cam0\"\noutput = \"" +
                 dir / "f-{frame}" + "\"\n");
  const std::string render = loaded_files("run -q " + dir / "render.toml");
  EXPECT_TRUE(std::filesystem::exists(dir / "f-1.png") && std::filesystem::exists(dir / "f-1.exr"));
  // The check below can fail: a job that asks for an OpenColorIO display loads the plugin and OIIO.
  write_text(dir / "display.toml", display_job(dir));
  const std::string with_plugin = loaded_files("run -q " + dir / "display.toml");
  EXPECT_NE(with_plugin.find("hv_image_oiio.so"), std::string::npos) << with_plugin;
  EXPECT_NE(with_plugin.find("libOpenImageIO"), std::string::npos) << with_plugin;

  for (const auto& [what, files] : std::vector<std::pair<std::string, std::string>>{
           {"synth", synth},
           {"ingest", ingest},
           {"run (slice, render.splat to PNG and EXR)", render}}) {
    EXPECT_EQ(files.find("libOpenImageIO"), std::string::npos) << "hv " << what << " loaded:\n"
                                                               << files;
    EXPECT_EQ(files.find("hv_image_oiio"), std::string::npos) << "hv " << what;
    std::printf("hv %s: %zu shared objects\n", what.c_str(),
                static_cast<size_t>(std::count(files.begin(), files.end(), '\n')));
  }
  for (const std::string& args :
       {std::string("--version"), std::string("ops"), "info " + dir / "store",
        "check " + dir / "store", "log " + dir / "store"}) {
    const std::string files = loaded_files(args);
    EXPECT_EQ(files.find("libOpenImageIO"), std::string::npos) << "hv " << args << " loaded:\n"
                                                               << files;
    EXPECT_EQ(files.find("libopenvdb"), std::string::npos) << "hv " << args << " loaded:\n"
                                                           << files;
    EXPECT_EQ(files.find("hv_image_oiio"), std::string::npos) << "hv " << args;
    std::printf("hv %s: %zu shared objects\n", args.c_str(),
                static_cast<size_t>(std::count(files.begin(), files.end(), '\n')));
  }
  std::printf("hv run with an OpenColorIO display: %zu shared objects\n",
              static_cast<size_t>(std::count(with_plugin.begin(), with_plugin.end(), '\n')));
}

TEST(Plugins, AMissingPluginIsOneErrorNamingItAndWhereItWasLookedFor) {
  ScratchDir dir("plugins-missing");
  const std::string env = "HV_PLUGIN_DIR=" + dir / "nowhere" + " ";
  // Needing no plugin, these still run.
  EXPECT_EQ(run_command(env + HV_BINARY + " --version").exit_code, 0);
  ASSERT_EQ(run_command(env + HV_BINARY + " synth " + dir / "capture" +
                        " --cameras 1 --width 32 --height 24 --frames 1")
                .exit_code,
            0);
  ASSERT_EQ(
      run_command(env + HV_BINARY + " ingest -q " + dir / "capture/capture.toml " + dir / "store")
          .exit_code,
      0);
  write_text(dir / "display.toml", display_job(dir));
  const RunResult r = run_command(env + HV_BINARY + " run -q " + dir / "display.toml");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("hv_image_oiio.so"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(dir / "nowhere"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("HV_PLUGIN_DIR"), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
}

}  // namespace
}  // namespace hv::test
