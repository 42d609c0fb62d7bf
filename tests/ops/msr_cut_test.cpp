// The 4D graph cut on real footage, painted as a user paints it (issue: the cut on the
// MSR Breakdancers sample): one marquee and screen strokes in cam0's image, the cutout
// rendered in cam0 and cam1 and scored against a hand-drawn mask of the dancer
// (tests/ops/data/breakdancers-f000-dancer.txt).
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "tests/support/test_support.h"

namespace hv {
namespace {

constexpr int kWidth = 1024, kHeight = 768;

// The hand-drawn polygons, by camera.
std::map<std::string, std::vector<std::pair<double, double>>> dancer_masks() {
  std::ifstream f(std::string(HV_SOURCE_DIR) + "/tests/ops/data/breakdancers-f000-dancer.txt");
  std::map<std::string, std::vector<std::pair<double, double>>> out;
  std::string line;
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream in(line);
    std::string cam, xy;
    in >> cam;
    while (in >> xy) {
      double x = 0, y = 0;
      if (std::sscanf(xy.c_str(), "%lf,%lf", &x, &y) == 2) out[cam].emplace_back(x, y);
    }
  }
  return out;
}

bool inside(const std::vector<std::pair<double, double>>& poly, double x, double y) {
  bool in = false;
  for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const auto [xi, yi] = poly[i];
    const auto [xj, yj] = poly[j];
    if ((yi > y) != (yj > y) && x < (xj - xi) * (y - yi) / (yj - yi) + xi) in = !in;
  }
  return in;
}

// The alpha channel of a cutout PNG, as a mask (alpha >= 0.5).
std::vector<uint8_t> cutout_mask(const std::string& path) {
  auto in = OIIO::ImageInput::open(path);
  if (!in || in->spec().width != kWidth || in->spec().height != kHeight ||
      in->spec().nchannels != 4)
    return {};
  std::vector<uint8_t> px(static_cast<size_t>(kWidth) * kHeight * 4);
  if (!in->read_image(0, 0, 0, 4, OIIO::TypeDesc::UINT8, px.data())) return {};
  std::vector<uint8_t> m(static_cast<size_t>(kWidth) * kHeight);
  for (size_t i = 0; i < m.size(); ++i) m[i] = px[4 * i + 3] >= 128;
  return m;
}

double iou(const std::vector<uint8_t>& cut, const std::vector<std::pair<double, double>>& poly) {
  uint64_t both = 0, either = 0;
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      const bool a = cut[static_cast<size_t>(y) * kWidth + x], b = inside(poly, x, y);
      both += a && b;
      either += a || b;
    }
  }
  return either ? static_cast<double>(both) / either : 0;
}

// Frame 0 of both cameras, ingested once.
class MsrCut : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::ScratchDir("msrcut");
    const std::string data = test::shared_data() + "/msr_breakdancers_2cam";
    test::RunResult r = test::run_hv("capture import-msr " + data +
                                     "/calibParams-breakdancers-cam0-cam1.txt --frames 0:0 -o " +
                                     *dir_ / "capture.toml");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    r = test::run_hv("ingest -q " + *dir_ / "capture.toml " + *dir_ / "store");
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  static void TearDownTestSuite() { delete dir_; }
  static test::ScratchDir* dir_;
};
test::ScratchDir* MsrCut::dir_ = nullptr;

// The strokes (tests/ops/data/breakdancers-f000-strokes.toml): one marquee and 12 strokes
// in cam0's image, as a user paints them.
std::string strokes() {
  return test::read_text(std::string(HV_SOURCE_DIR) +
                         "/tests/ops/data/breakdancers-f000-strokes.toml");
}

// alone: also the cam0 cutout without the rest of the scene as free-space evidence
// (render/splat.h), last.
std::string cut_job(const test::ScratchDir& d, const std::string& strokes, bool alone = false) {
  std::string job = "[job]\nstore = \"" + d / "store" +
                    "\"\n\n[[step]]\nop = \"ops.select.graphcut\"\nname = \"dancer\"\n" + strokes +
                    "\n[[step]]\nop = \"ops.slice\"\nkind = \"time\"\n";
  for (const char* cam : {"cam0", "cam1"}) {
    job += std::string("\n[[step]]\nop = \"render.splat\"\ncamera = \"") + cam +
           "\"\nselection = \"dancer\"\nexr = false\noutput = \"" + d / "cut-" + cam + "\"\n";
  }
  if (alone)
    job +=
        "\n[[step]]\nop = \"render.splat\"\ncamera = \"cam0\"\nselection = \"dancer\"\nevidence = "
        "false\n"
        "exr = false\noutput = \"" +
        d / "alone-cam0" + "\"\n";
  return job;
}

TEST_F(MsrCut, ScreenStrokesCutTheDancerInBothViews) {
  const test::ScratchDir& d = *dir_;
  test::write_text(d / "cut.toml", cut_job(d, strokes(), true));
  test::RunResult r = test::run_hv("run -q --summary " + d / "cut.json " + d / "cut.toml");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto masks = dancer_masks();
  ASSERT_EQ(masks.size(), 2u);
  double score[2] = {0, 0};
  for (int c = 0; c < 2; ++c) {
    const std::string cam = "cam" + std::to_string(c);
    const std::vector<uint8_t> cut = cutout_mask(d / ("cut-" + cam + ".png"));
    ASSERT_FALSE(cut.empty()) << cam;
    score[c] = iou(cut, masks.at(cam));
  }
  const double alone = iou(cutout_mask(d / "alone-cam0.png"), masks.at("cam0"));
  // The lasso bound: the samples inside both masks (a lasso in each view, intersected),
  // rendered the same way. It is above what a cut in 3D can reach: it counts the wall
  // samples that cam0's depth puts behind the dancer's sock, which lie inside cam1's
  // outline too (docs/selection.md, "What the gap to 0.93 was made of").
  const std::string lasso = "[[step]]\nop = \"ops.select\"\nname = \"dancer\"\ntool = \"lasso\"\n";
  std::string best = "[job]\nstore = \"" + d / "store" + "\"\n\n";
  for (const char* cam : {"cam0", "cam1"}) {
    std::string poly;
    for (const auto& [x, y] : masks.at(cam))
      poly += (poly.empty() ? "" : ", ") + std::to_string(x) + ", " + std::to_string(y);
    best += lasso + "camera = \"" + cam + "\"\npolygon = [" + poly + "]\n" +
            (std::string(cam) == "cam1" ? "mode = \"intersection\"\n" : "") + "\n";
  }
  std::string render = cut_job(d, "");
  best += render.substr(render.find("[[step]]\nop = \"ops.slice\""));
  for (const char* cam : {"cam0", "cam1"}) {
    const std::string out = d / "cut-" + cam, to = d / "best-" + cam;
    best.replace(best.find(out + "\""), out.size(), to);
  }
  test::write_text(d / "best.toml", best);
  r = test::run_hv("run -q " + d / "best.toml");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  double bound[2];
  for (int c = 0; c < 2; ++c) {
    const std::string cam = "cam" + std::to_string(c);
    bound[c] = iou(cutout_mask(d / ("best-" + cam + ".png")), masks.at(cam));
  }
  const nlohmann::json j = nlohmann::json::parse(test::read_text(d / "cut.json"));
  const nlohmann::json& cut = j.at("steps").at(0).at("details");
  std::printf(
      "[ figures  ] Breakdancers frame 0, 1 marquee + 12 strokes in cam0: IoU %.3f in cam0, %.3f "
      "in cam1 "
      "against the hand-drawn masks (the lasso bound: %.3f, %.3f); %llu ROI nodes, %llu selected, "
      "%llu components (%llu with %llu nodes "
      "reached by no stroke), build %.2f s, max-flow %.2f s\n",
      score[0], score[1], bound[0], bound[1], cut.at("roi_nodes").get<unsigned long long>(),
      cut.at("selected").get<unsigned long long>(), cut.at("components").get<unsigned long long>(),
      cut.at("unseeded_components").get<unsigned long long>(),
      cut.at("unseeded_nodes").get<unsigned long long>(), cut.at("build_seconds").get<double>(),
      cut.at("solve_seconds").get<double>());
  // Measured 0.932 and 0.917 (the 0.93 and 0.90), against lasso bounds of 0.969
  // and 0.965 (about 0.95 without the wall samples under the sock; docs/selection.md,
  // "What the gap to 0.93 was made of"). At its own view a cutout is the camera's samples of the
  // selection, so these are the cut's own figures: cam0's selected samples, pixel by
  // pixel, score 0.9316 against its mask.
  EXPECT_GE(score[0], 0.93);
  std::printf(
      "[ figures  ] the cam0 cutout without the free-space evidence: IoU %.4f, with it %.4f\n",
      alone, score[0]);
  EXPECT_GT(score[0], alone + 0.001) << "cam1's samples past cam0's outline are carved";
  EXPECT_GE(score[1], 0.90);
  for (double b : bound)
    EXPECT_GT(b, 0.95) << "the depth maps hold the dancer as the masks draw him";
  // Feedback: every stroke's samples, and the arcs each rule dropped.
  ASSERT_EQ(cut.at("object_strokes").size(), 6u);
  ASSERT_EQ(cut.at("background_strokes").size(), 6u);
  for (const char* side : {"object_strokes", "background_strokes"}) {
    for (const auto& s : cut.at(side)) EXPECT_GT(s.at("samples").get<uint64_t>(), 100u) << s.dump();
  }
  EXPECT_GT(cut.at("arcs").at("grid").get<uint64_t>(), 0u);
  EXPECT_GT(cut.at("dropped").at("depth_jump").get<uint64_t>(), 0u);
}

// Bad strokes and regions: one error naming the stroke or option, exit 1, and the store
// as it was (no new version).
TEST_F(MsrCut, BadStrokesAndEmptyRegionsAreNamedAndWriteNothing) {
  const test::ScratchDir& d = *dir_;
  const std::string before = test::store_digest(d / "store");
  const std::string object = "object_strokes = [{camera = \"cam0\", points = [430, 450]}]\n";
  const std::string background =
      "background_strokes = [{camera = \"cam0\", points = [350, 665]}]\n";
  const std::string roi = "roi_marquees = [{camera = \"cam0\", points = [340, 320, 700, 690]}]\n";
  // A view that looks away from the scene (world z grows into it).
  const std::string away =
      "\n[[step]]\nop = \"render.splat\"\ncamera = \"matrix\"\nworld_to_camera = [-1, 0, 0, 0, 0, "
      "1, 0, "
      "0, 0, 0, -1, 0]\noutput = \"" +
      d / "away" + "\"\n";
  struct Case {
    std::string name, strokes, extra, expect;
  } cases[] = {
      {"a stroke camera that does not exist",
       roi + object + "background_strokes = [{camera = \"cam7\", points = [350, 665]}]\n", "",
       "background_strokes[0]: no capture camera 'cam7'"},
      {"a view that is no render step",
       roi + object + "background_strokes = [{view = 1, points = [350, 665]}]\n", "",
       "background_strokes[0]: view = 1 must be the number of a render step"},
      {"a side whose only stroke is on empty pixels",
       roi + object + "background_strokes = [{view = 5, points = [320, 240, 330, 250]}]\n", away,
       "option 'background_strokes': no background stroke touches a sample in the region of "
       "interest"},
      {"a region of interest that holds no samples",
       "roi_marquees = [{camera = \"cam0\", points = [0, 0, 40, 40]}, {camera = \"cam1\", points = "
       "[980, 720, 1020, "
       "760]}]\n" +
           object + background,
       "", "option 'roi_marquees': the region of interest holds no samples"},
  };
  for (const Case& c : cases) {
    test::write_text(d / "bad.toml", cut_job(d, c.strokes) + c.extra);  // `away` is step 5
    test::RunResult r = test::run_hv("run -q " + d / "bad.toml");
    EXPECT_EQ(r.exit_code, 1) << c.name << ": " << r.output;
    EXPECT_NE(r.output.find(c.expect), std::string::npos) << c.name << ": " << r.output;
    // One error line (and, for the stroke on empty pixels, the warning that skipped it).
    const bool skipped = c.extra == away;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), skipped ? 2 : 1) << c.name << "\n"
                                                                                   << r.output;
    if (skipped) {
      EXPECT_NE(r.output.find("background_strokes[0]: the stroke hits no surface in its view at "
                              "frame 0; it is skipped"),
                std::string::npos)
          << r.output;
    }
    EXPECT_EQ(test::store_digest(d / "store"), before) << c.name;
    std::remove((d / "bad.toml.journal").c_str());
  }
}

// Strokes that add no seed are skipped with a warning naming each, and the cut runs on the
// others: one over pixels with no surface in its view, one outside the region of interest.
TEST_F(MsrCut, StrokesThatAddNoSeedAreSkippedWithAWarning) {
  const test::ScratchDir& d = *dir_;
  const std::string away =
      "\n[[step]]\nop = \"render.splat\"\ncamera = \"matrix\"\nworld_to_camera = [-1, 0, 0, 0, 0, "
      "1, 0, "
      "0, 0, 0, -1, 0]\noutput = \"" +
      d / "away" + "\"\n";
  const std::string strokes =
      "roi_marquees = [{camera = \"cam0\", points = [340, 320, 700, 690]}]\n"
      "object_strokes = [{camera = \"cam0\", points = [430, 450]}, {view = 5, points = [320, 240, "
      "330, 250]}]\n"
      "background_strokes = [{camera = \"cam0\", points = [350, 665]}, {camera = \"cam0\", points "
      "= [100, 100]}]\n";
  test::write_text(d / "skip.toml", cut_job(d, strokes) + away);
  test::RunResult r = test::run_hv("run -q " + d / "skip.toml");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(
      r.output.find(
          "object_strokes[1]: the stroke hits no surface in its view at frame 0; it is skipped"),
      std::string::npos)
      << r.output;
  EXPECT_NE(
      r.output.find(
          "background_strokes[1]: touches no sample in the region of interest; it is skipped"),
      std::string::npos)
      << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 2) << r.output;
}

// The cause of the failure on this footage, isolated: 8-bit inverse depth puts
// neighbouring samples on separate depth layers, which the paper's 3D k-nearest
// neighbours do not join, and normals from those layers differ by more than the normal
// rule allows. Without the pixel-grid arcs and the slope window the graph falls apart
// into thousands of components no stroke reaches, and the cut is far worse.
TEST_F(MsrCut, WithoutGridArcsAndSlopeWindowTheGraphFallsApart) {
  const test::ScratchDir& d = *dir_;
  test::RunResult r =
      test::run_hv("ingest -q --slope-window 1 " + d / "capture.toml " + d / "store-w1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::string paper = strokes();
  paper.replace(paper.find("grid_arcs = true"), 16, "grid_arcs = false");
  std::string job = cut_job(d, paper);
  job.replace(job.find(d / "store"), (d / "store").size(), d / "store-w1");
  test::write_text(d / "paper.toml", job);
  r = test::run_hv("run -q --summary " + d / "paper.json " + d / "paper.toml");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json cut =
      nlohmann::json::parse(test::read_text(d / "paper.json")).at("steps").at(0).at("details");
  const double cam0 = iou(cutout_mask(d / "cut-cam0.png"), dancer_masks().at("cam0"));
  std::printf(
      "[ figures  ] the paper's 3D-kNN graph on central-difference normals: %llu components, %llu "
      "nodes "
      "reached by no stroke, %llu arcs dropped by the normal rule; IoU %.3f in cam0\n",
      cut.at("components").get<unsigned long long>(),
      cut.at("unseeded_nodes").get<unsigned long long>(),
      cut.at("dropped").at("normal").get<unsigned long long>(), cam0);
  EXPECT_GT(cut.at("components").get<uint64_t>(), 1000u);
  EXPECT_LT(cam0, 0.85);
}

}  // namespace
}  // namespace hv
