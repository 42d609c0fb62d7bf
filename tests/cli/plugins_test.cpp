// The plugins (store/plugin.h): commands that touch no image or VDB never load OpenImageIO
// or OpenVDB, nor do an ingest of PNG and EXR footage and a render job; a command that
// writes other images (hv synth) loads the image plugin, and a missing plugin is one error
// naming it and where it was looked for.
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

TEST(Plugins, CommandsWithoutImagesLoadNeitherOpenImageIONorOpenVDB) {
  ScratchDir dir("plugins");
  const std::string synth = "synth " + dir / "capture" + " --cameras 1 --width 32 --height 24 --frames 2";
  const std::string with_images = loaded_files(synth);
  // The check below can fail: an image command does load both the plugin and OIIO.
  EXPECT_NE(with_images.find("hv_image_oiio.so"), std::string::npos) << with_images;
  EXPECT_NE(with_images.find("libOpenImageIO"), std::string::npos) << with_images;
  ASSERT_EQ(run_hv("ingest " + dir / "capture/capture.toml " + dir / "store").exit_code, 0);
  // PNG and EXR footage is decoded by hv's own readers (store/src/image_direct.h).
  const std::string ingest = loaded_files("ingest -q " + dir / "capture/capture.toml " + dir / "store2");
  EXPECT_EQ(ingest.find("libOpenImageIO"), std::string::npos) << "hv ingest loaded:\n" << ingest;
  EXPECT_EQ(ingest.find("hv_image_oiio"), std::string::npos) << "hv ingest loaded:\n" << ingest;
  std::printf("hv ingest: %zu shared objects\n", static_cast<size_t>(std::count(ingest.begin(), ingest.end(), '\n')));
  // Nor does a render job: its PNG frames are encoded with libpng directly, its EXRs with OpenEXR.
  write_text(dir / "render.toml", "[job]\nstore = \"" + dir / "store" + "\"\n\n[[step]]\nop = \"ops.slice\"\n\n"
                                  "[[step]]\nop = \"render.splat\"\ncamera = \"cam0\"\noutput = \"" + dir / "f-{frame}" + "\"\n");
  const std::string render = loaded_files("run -q " + dir / "render.toml");
  EXPECT_EQ(render.find("libOpenImageIO"), std::string::npos) << "hv run loaded:\n" << render;
  EXPECT_TRUE(std::filesystem::exists(dir / "f-1.png") && std::filesystem::exists(dir / "f-1.exr"));
  std::printf("hv run (slice, render.splat to PNG and EXR): %zu shared objects\n",
              static_cast<size_t>(std::count(render.begin(), render.end(), '\n')));

  for (const std::string& args : {std::string("--version"), std::string("ops"), "info " + dir / "store",
                                  "check " + dir / "store", "log " + dir / "store"}) {
    const std::string files = loaded_files(args);
    EXPECT_EQ(files.find("libOpenImageIO"), std::string::npos) << "hv " << args << " loaded:\n" << files;
    EXPECT_EQ(files.find("libopenvdb"), std::string::npos) << "hv " << args << " loaded:\n" << files;
    EXPECT_EQ(files.find("hv_image_oiio"), std::string::npos) << "hv " << args;
    std::printf("hv %s: %zu shared objects\n", args.c_str(),
                static_cast<size_t>(std::count(files.begin(), files.end(), '\n')));
  }
  std::printf("hv synth: %zu shared objects\n", static_cast<size_t>(std::count(with_images.begin(), with_images.end(), '\n')));
}

TEST(Plugins, AMissingPluginIsOneErrorNamingItAndWhereItWasLookedFor) {
  ScratchDir dir("plugins-missing");
  const std::string env = "HV_PLUGIN_DIR=" + dir / "nowhere" + " ";
  // Needing no plugin, these still run.
  EXPECT_EQ(run_command(env + HV_BINARY + " --version").exit_code, 0);
  const RunResult r = run_command(env + HV_BINARY + " synth " + dir / "capture" + " --cameras 1 --width 32 --height 24 --frames 1");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("hv_image_oiio.so"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(dir / "nowhere"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("HV_PLUGIN_DIR"), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
}

}  // namespace
}  // namespace hv::test
