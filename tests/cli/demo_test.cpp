// hv demo (the README's first command) end to end on small footage: every output it
// announces exists, and the graph-cut cutout holds the walking figure and little else.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "tests/support/test_support.h"

namespace hv {
namespace {

namespace fs = std::filesystem;

TEST(Demo, RunsEndToEndAndWritesEveryOutput) {
  test::ScratchDir d("demo");
  const test::RunResult r =
      test::run_hv("demo --dir " + d / "demo" + " --frames 6 --width 160 --height 120");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* out : {"renders/cutout/frame-0005.exr", "renders/cutout/frame-0005.png",
                          "renders/flyaround/frame-0005.png", "renders/points/frame-0005.ply",
                          "renders/spacetime-slice.png", "ingest-summary.json", "job-summary.json",
                          "demo-job.toml"}) {
    EXPECT_TRUE(fs::exists(d / ("demo/" + std::string(out)))) << out;
  }
  const auto j = nlohmann::json::parse(test::read_text(d / "demo/job-summary.json"));
  const auto& cut = j.at("steps").at(0);
  EXPECT_EQ(cut.at("op"), "ops.select.graphcut");
  EXPECT_GT(cut.at("samples").get<uint64_t>(), 1000u) << "the cutout must hold the figure";
  auto step = [&](const std::string& op, int nth) {
    for (const auto& s : j.at("steps")) {
      if (s.at("op") == op && nth-- == 0) return s;
    }
    ADD_FAILURE() << "no step " << op;
    return nlohmann::json::object({{"samples", 0}});
  };
  // The edits: the twin is as large as the figure; the ball's samples go.
  EXPECT_EQ(step("edit.clone", 0).at("samples"), cut.at("samples"));
  EXPECT_GT(step("ops.select", 0).at("samples").get<uint64_t>(), 500u) << "the ball";
  EXPECT_EQ(step("edit.delete", 0).at("samples"), step("ops.select", 0).at("samples"));
  // The cutout renders only the selection: far fewer samples than the fly-around.
  EXPECT_LT(step("render.splat", 0).at("samples").get<uint64_t>(),
            step("render.splat", 1).at("samples").get<uint64_t>() / 5);
}

// hv demo --shot: the two example jobs built into hv, on two captures it makes itself.
// What the frames show is tests/cli/shot_test.cpp's; here, that the demo's glue (the
// captures, the props, the built-in jobs and their variables) makes every output.
TEST(Demo, ShotMakesTheCompositingShotFromNothing) {
  test::ScratchDir d("demo-shot");
  const test::RunResult r = test::run_hv("demo --shot --dir " + d / "demo" +
                                         " --frames 4 --width 64 --height 48 --cameras 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* out : {"shot/shot-0000.png", "shot/shot-0003.exr", "lounge/props/teapot.obj",
                          "fig10-12.toml", "fig10-12-summary.json", "select-figure-summary.json"}) {
    EXPECT_TRUE(fs::exists(d / ("demo/" + std::string(out)))) << out;
  }
  EXPECT_NE(r.output.find("shot/shot-0002.png"), std::string::npos)
      << "names a frame to look at: " << r.output;
  const auto j = nlohmann::json::parse(test::read_text(d / "demo/fig10-12-summary.json"));
  int inserted = 0;
  for (const auto& s : j.at("steps")) {
    if (s.at("op").get<std::string>().rfind("composite.", 0) == 0)
      inserted += s.at("samples").get<uint64_t>() > 0;
  }
  EXPECT_EQ(inserted, 3) << "the poster, the video and the teapot";
}

}  // namespace
}  // namespace hv
