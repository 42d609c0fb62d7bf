// Memory is a contract: an ingest whose store is more than 10x --mem, a render of every
// frame of that store, and a graph cut whose region of interest needs more than --mem,
// stay under --mem plus the fixed overhead of the process (libraries, TBB), measured as
// the peak RSS of the same command on one tiny frame.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "ingest/synth/synth.h"
#include "tests/support/test_support.h"

namespace hv {
namespace {

uint64_t peak_of(const std::string& summary) {
  return nlohmann::json::parse(test::read_text(summary)).at("peak_rss_bytes").get<uint64_t>();
}

// Synthetic footage of 2 cameras at `dir`/`name`, and a 64x48 copy of it over
// `tiny_frames` frames at `dir`/`name`-tiny (the fixed overhead's run).
void synthesise_pair(const std::string& dir, int width, int height, int frames, int tiny_frames,
                     Capture* cap, Capture* tiny) {
  SynthOptions o;
  o.cameras = 2;
  o.width = width;
  o.height = height;
  o.frames = frames;
  ASSERT_TRUE(synthesise(o, dir + "/cap", cap).is_ok());
  o.frames = tiny_frames;
  o.width = 64;
  o.height = 48;
  ASSERT_TRUE(synthesise(o, dir + "/tiny", tiny).is_ok());
}

TEST(Memory, IngestAndRenderOfAStoreTenTimesTheBudgetStayUnderIt) {
  test::ScratchDir d("memory");
  Capture cap, tcap;
  // About 21 stored bytes a sample: 180 frames of 2 x 320 x 240 make ~560 MB.
  ASSERT_NO_FATAL_FAILURE(synthesise_pair(d.path(), 320, 240, 180, 1, &cap, &tcap));

  test::RunResult r =
      test::run_hv("ingest -q --summary " + d / "tiny.json" + " " + tcap.path + " " + d / "t");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const uint64_t overhead = peak_of(d / "tiny.json");

  const uint64_t mem = 48ull << 20;
  r = test::run_hv("ingest -q --mem 48M --summary " + d / "big.json" + " " + cap.path + " " +
                   d / "s");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(test::read_text(d / "big.json"));
  const uint64_t peak = j.at("peak_rss_bytes").get<uint64_t>();
  const uint64_t on_disk = j.at("store").at("bytes_on_disk").get<uint64_t>();
  const uint64_t raw = j.at("surfels_written").get<uint64_t>() * sizeof(Hypersurfel);
  std::printf(
      "[ figures  ] --mem %llu MiB: peak RSS %.1f MiB = fixed %.1f MiB + %.1f MiB; store %.1f MiB "
      "on disk "
      "(%.1f MiB decoded), %d frame(s) in flight\n",
      static_cast<unsigned long long>(mem >> 20), peak / 1048576.0, overhead / 1048576.0,
      (peak - std::min(peak, overhead)) / 1048576.0, on_disk / 1048576.0, raw / 1048576.0,
      j.at("frames_in_flight").get<int>());
  EXPECT_GE(on_disk, 10 * mem) << "the data must be many times the budget";
  EXPECT_LE(peak, overhead + mem);

  // The same store rendered, every frame through cam0: the slices are read (in parallel
  // batches, ops/slice_reader.h), splatted and written one frame a unit, as many units in
  // flight as the budget allows. Under 56 MiB, not 48: at 48 MiB one unit peaks 46–48 MiB
  // above the fixed part, too near the line for a test that must not flake
  // (docs/PERFORMANCE.md, "Memory").
  const uint64_t render_mem = 56ull << 20;
  auto render_job = [&](const std::string& store, const std::string& out) {
    return "[job]\nstore = \"" + store +
           "\"\n\n[[step]]\nop = \"ops.slice\"\nkind = \"time\"\n\n[[step]]\n" +
           "op = \"render.splat\"\ncamera = \"cam0\"\nexr = false\noutput = \"" + out + "\"\n";
  };
  test::write_text(d / "tiny-render.toml", render_job(d / "t", d / "tiny-frames"));
  test::write_text(d / "render.toml", render_job(d / "s", d / "frames-{frame:04}"));
  r = test::run_hv("run -q --summary " + d / "tiny-render.json " + d / "tiny-render.toml");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const uint64_t render_overhead = peak_of(d / "tiny-render.json");
  r = test::run_hv("run -q --mem 56M --summary " + d / "render.json " + d / "render.toml");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto rj = nlohmann::json::parse(test::read_text(d / "render.json"));
  const uint64_t render_peak = rj.at("peak_rss_bytes").get<uint64_t>();
  const auto& splat =
      rj.at("steps").back();  // the slice is the render's, not a step of its own in the report
  ASSERT_EQ(splat.at("op").get<std::string>(), "render.splat");
  std::printf(
      "[ figures  ] render of every frame under --mem 56 MiB: %d frames in %.1f s, %llu samples, "
      "peak RSS "
      "%.1f MiB = fixed %.1f MiB + %.1f MiB, %d unit(s) in flight\n",
      splat.at("units").get<int>(), splat.at("seconds").get<double>(),
      static_cast<unsigned long long>(splat.at("samples").get<uint64_t>()), render_peak / 1048576.0,
      render_overhead / 1048576.0,
      (render_peak - std::min(render_peak, render_overhead)) / 1048576.0,
      rj.at("units_in_flight").get<int>());
  EXPECT_EQ(splat.at("units").get<int>(), 180);
  EXPECT_EQ(splat.at("outputs").get<int>(), 180);
  EXPECT_GE(on_disk, 10 * render_mem) << "the data must be many times the budget";
  EXPECT_LE(render_peak, render_overhead + render_mem);
}

// The demo's strokes (jobs/cli/cmd_demo.cpp): the figure walks from x = -1.1 at 0.55 m/s.
// Background paint lies on the middle frame only, so the windows before it hold no
// background seeds and are decided by colour and smoothness alone; with the pixel-grid
// arcs (denser intra-frame coupling) the windowed cut then selects 6 % more than the whole
// one (docs/selection.md). The 3D-kNN graph of the paper is what the windowing is checked on.
std::string graphcut_job(const std::string& store, int frames, double fps, double radius) {
  auto x = [&](int f) { return std::to_string(-1.1 + 0.55 * f / fps); };
  const int last = frames - 1, mid = frames / 2;
  return "[job]\nstore = \"" + store +
         "\"\n\n[[step]]\nop = \"ops.select.graphcut\"\nname = \"figure\"\n" + "roi = [" +
         std::to_string(-1.1 - 0.5) + ", -0.1, -1.2, " +
         std::to_string(-1.1 + 0.55 * last / fps + 0.5) + ", 2.0, 0.0]\nobject = [" + x(0) +
         ", 1.25, -0.6, 0, " + x(0) + ", 0.7, -0.6, 0, " + x(last) + ", 1.25, " +
         std::to_string(-0.6 + 0.15 * std::sin(0.7 * last / fps)) + ", " + std::to_string(last) +
         "]\n" + "background = [" + std::to_string(-1.1 + 0.55 * mid / fps + 0.5) +
         ", 0.0, -0.6, " + std::to_string(mid) + ", " +
         std::to_string(-1.1 + 0.55 * mid / fps - 0.5) + ", 0.0, -0.3, " + std::to_string(mid) +
         "]\nradius = " + std::to_string(radius) + "\ngrid_arcs = false\n";
}

TEST(Memory, GraphCutLargerThanTheBudgetRunsInWindowsUnderIt) {
  test::ScratchDir d("memcut");
  const int frames = 48, tiny_frames = 2;
  Capture cap, tcap;
  ASSERT_NO_FATAL_FAILURE(synthesise_pair(d.path(), 160, 120, frames, tiny_frames, &cap, &tcap));
  for (const auto& [c, s] :
       {std::pair<std::string, std::string>{cap.path, "s"}, {tcap.path, "t"}}) {
    test::RunResult r = test::run_hv("ingest -q " + c + " " + d / s);
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  test::write_text(d / "tiny.toml", graphcut_job(d / "t", tiny_frames, cap.fps, 0.3));
  test::write_text(d / "big.toml", graphcut_job(d / "s", frames, cap.fps, 0.08));
  test::RunResult r = test::run_hv("run -q --summary " + d / "tiny.json" + " " + d / "tiny.toml");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const uint64_t overhead = peak_of(d / "tiny.json");
  // One window when the budget holds the whole graph; windows under 64 MiB.
  r = test::run_hv("run -q --mem 2G --summary " + d / "whole.json" + " " + d / "big.toml");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const uint64_t mem = 64ull << 20;
  r = test::run_hv("run -q --mem 64M --summary " + d / "windowed.json" + " " + d / "big.toml");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto whole = nlohmann::json::parse(test::read_text(d / "whole.json"));
  const auto windowed = nlohmann::json::parse(test::read_text(d / "windowed.json"));
  const uint64_t peak_whole = whole.at("peak_rss_bytes").get<uint64_t>();
  const uint64_t peak = windowed.at("peak_rss_bytes").get<uint64_t>();
  const auto& sw = whole.at("steps").at(0);
  const auto& sn = windowed.at("steps").at(0);
  const double n_whole = sw.at("samples").get<double>(),
               n_windowed = sn.at("samples").get<double>();
  std::printf(
      "[ figures  ] graph cut over %d frames: one window, peak RSS %.1f MiB, %.0f selected, %.1f "
      "s; "
      "--mem 64 MiB: %d windows, peak RSS %.1f MiB = fixed %.1f MiB + %.1f MiB, %.0f selected, "
      "%.1f s\n",
      frames, peak_whole / 1048576.0, n_whole, sw.at("seconds").get<double>(),
      sn.at("details").at("windows").get<int>(), peak / 1048576.0, overhead / 1048576.0,
      (peak - std::min(peak, overhead)) / 1048576.0, n_windowed, sn.at("seconds").get<double>());
  EXPECT_EQ(sw.at("details").at("windows").get<int>(), 1);
  EXPECT_GT(sn.at("details").at("windows").get<int>(), 2);
  EXPECT_GT(peak_whole, overhead + mem)
      << "the whole graph must not fit the budget, or the test proves nothing";
  EXPECT_LE(peak, overhead + mem);
  EXPECT_NEAR(n_windowed, n_whole, 0.01 * n_whole);
  // Without -q the step reports its parts: the frames read, then window by window the
  // frames cut, each with the time left.
  r = test::run_hv("run --mem 64M " + d / "big.toml");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string step = "step 1 (ops.select.graphcut): ";
  EXPECT_NE(r.output.find(step + "reading: 48/48 (100%) frames"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(step + "cutting: 48/48 (100%) frames"), std::string::npos) << r.output;
  EXPECT_LT(r.output.find(step + "reading: done 48 frames"), r.output.find(step + "cutting: "))
      << r.output;
  int partial = 0;  // lines part-way through the cut, with an estimate
  for (size_t at = r.output.find(step + "cutting: "); at != std::string::npos;
       at = r.output.find(step + "cutting: ", at + 1)) {
    const std::string line = r.output.substr(at, r.output.find('\n', at) - at);
    partial += line.find("/48 (100%)") == std::string::npos &&
               line.find("done") == std::string::npos && line.find(", ETA ") != std::string::npos;
  }
  EXPECT_GE(partial, 2) << "a windowed cut reports frames as its windows commit them: " << r.output;
}

}  // namespace
}  // namespace hv
