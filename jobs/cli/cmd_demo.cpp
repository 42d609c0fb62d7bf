// hv demo: the main job on its embedded default footage (synthesise, ingest, summarise).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "ingest/synth/synth.h"
#include "jobs/cli/commands.h"

namespace hv::cli {
namespace {

// The demo's job: the walking figure selected by graph cut and rendered as a cutout; then
// edited (Sect. 5): cloned, the clone mirrored to walk the other way half a second later,
// and the ball deleted; a camera flying around the room over the whole sequence (frames,
// MP4) shows both figures; point clouds; and one oblique space-time slice (Sect. 3.2): a
// line drawn across cam1's view, which shows the walking figures' trajectories over time.
std::string demo_job(int width, int height, int frames, double fps) {
  // The synthetic figure walks from x = -1.1 at 0.55 m/s (ingest/synth/synth.cpp); the
  // strokes below sit on it and on the floor beside it, the way a user would paint them.
  auto figure_x = [&](int f) { return -1.1 + 0.55 * f / fps; };
  const int mid = frames / 2, last = frames - 1;
  auto num = [](double v) { return std::to_string(v); };
  const std::string object = num(figure_x(0)) + ", 1.25, -0.6, 0, " + num(figure_x(0)) +
                             ", 0.7, -0.6, 0, " + num(figure_x(last)) + ", 1.25, " +
                             num(-0.6 + 0.15 * std::sin(0.7 * last / fps)) + ", " +
                             std::to_string(last);
  const std::string background = num(figure_x(mid) + 0.5) + ", 0.0, -0.6, " + std::to_string(mid) +
                                 ", " + num(figure_x(mid) - 0.5) + ", 0.0, -0.3, " +
                                 std::to_string(mid);
  const std::string roi =
      num(figure_x(0) - 0.5) + ", -0.1, -1.2, " + num(figure_x(last) + 0.5) + ", 2.0, 0.0";
  // The ball rests at (1.5, 0.35, -1.4), radius 0.35 m, all along: one sphere a frame.
  std::string ball;
  for (int f = 0; f < frames; ++f)
    ball += std::string(f ? ", " : "") + "1.5, 0.35, -1.4, " + std::to_string(f);
  const int half_second = static_cast<int>(std::lround(fps / 2));
  return R"(# hv demo job (written by 'hv demo'; run it again with: hv run demo-job.toml)
[vars]
root = "."

[job]
store = "${root}/store"
capture = "${root}/capture/capture.toml"

# The walking figure, cut out by 4D graph-cut object selection (Sect. 4.2-4.4).
[[step]]
op = "ops.select.graphcut"
name = "figure"
roi = [)" +
         roi + R"(]
object = [)" +
         object + R"(]
background = [)" +
         background + R"(]
radius = 0.08

# Editing (Sect. 5, docs/editing.md): a twin of the figure that walks the other way, half
# a second later and half a metre nearer the cameras; the ball goes.
[[step]]
op = "edit.clone"
selection = "figure"
select_as = "twin"
scale = [-1, 1, 1]
pivot = [)" +
         num(figure_x(mid)) + R"(, 0, 0]
time_shift = )" +
         std::to_string(half_second) + R"(
translate = [0, 0, 0.5]

[[step]]
op = "ops.select"
name = "ball"
tool = "spheres"
radius = 0.37
spheres = [)" +
         ball + R"(]

[[step]]
op = "edit.delete"
selection = "ball"

[[step]]
op = "ops.slice"
kind = "time"

[[step]]
op = "render.splat"
camera = "cam1"
selection = "figure"
output = "${root}/renders/cutout/frame-{frame:04}"

[[step]]
op = "render.splat"
camera = "orbit"
orbit_centre = [0.0, 1.0, -1.0]
orbit_radius = 3.6
orbit_height = 0.8
orbit_degrees = [-70, 70]
width = 640
height = 480
output = "${root}/renders/flyaround/frame-{frame:04}"
video = true

[[step]]
op = "export.points"
format = "ply"
output = "${root}/renders/points/frame-{frame:04}.ply"

[[step]]
op = "ops.slice"
kind = "line"
camera = "cam1"
from = [4, )" +
         std::to_string(height * 11 / 20) + R"(]
to = [)" +
         std::to_string(width - 5) + ", " + std::to_string(height * 11 / 20) + R"(]
thickness = 0.03
time_scale = 2.0

[[step]]
op = "render.splat"
camera = "auto"
width = 800
height = 600
output = "${root}/renders/spacetime-slice"
)";
}

}  // namespace

void add_demo(CLI::App& app, int* rc) {
  auto* cmd = app.add_subcommand(
      "demo", "End-to-end run on synthetic footage: synth -> ingest -> info -> render job");
  auto dir = std::make_shared<std::string>("hv-demo");
  auto synth = std::make_shared<SynthOptions>();
  auto ingest = std::make_shared<IngestArgs>();
  ingest->options.merge_voxel_m = 0.01;
  cmd->add_option("--dir", *dir, "Working folder (capture/ and store/ are written inside)")
      ->capture_default_str();
  cmd->add_option("--frames", synth->frames, "Frames to synthesise")->capture_default_str();
  cmd->add_option("--cameras", synth->cameras, "Cameras")->capture_default_str();
  cmd->add_option("--width", synth->width, "Image width")->capture_default_str();
  cmd->add_option("--height", synth->height, "Image height")->capture_default_str();
  cmd->add_option("--mem", ingest->mem, "Memory budget")->capture_default_str();
  cmd->add_option("--merge-voxel", ingest->options.merge_voxel_m,
                  "Redundancy reduction voxel, metres")
      ->capture_default_str();
  auto shot = std::make_shared<bool>(false);
  cmd->add_flag("--shot", *shot,
                "Make the compositing shot of the paper's Fig. 10-12 instead "
                "(docs/examples/fig10-12.toml): the "
                "room's figure pasted into a second capture with a clone, a poster, a video and a "
                "teapot, shadows "
                "and a camera path (DIR/shot/)");
  cmd->callback([=] {
    if (*shot) {
      *rc = run_demo_shot(*dir, *synth, *ingest);
      return;
    }
    const std::string cap_dir = *dir + "/capture", store_dir = *dir + "/store";
    std::error_code ec;
    std::filesystem::create_directories(*dir, ec);
    std::filesystem::remove_all(store_dir, ec);  // the demo always starts from scratch
    std::fprintf(stderr, "hv demo: 1/4 synthesising %d cameras x %d frames into %s\n",
                 synth->cameras, synth->frames, cap_dir.c_str());
    Capture capture;
    Status s = synthesise(*synth, cap_dir, &capture);
    if (!s.is_ok()) {
      *rc = report_error("demo", s);
      return;
    }
    std::fprintf(stderr, "hv demo: 2/4 ingesting into %s\n", store_dir.c_str());
    IngestArgs a = *ingest;
    a.manifest = capture.path;
    a.store = store_dir;
    a.summary = *dir + "/ingest-summary.json";
    *rc = run_ingest(a);
    if (*rc != 0) return;
    std::fprintf(stderr, "hv demo: 3/4 store summary (also: hv info %s --json)\n",
                 store_dir.c_str());
    *rc = print_info(store_dir, false);
    if (*rc != 0) return;
    const std::string job = *dir + "/demo-job.toml";
    {
      std::ofstream f(job);
      f << demo_job(synth->width, synth->height, synth->frames, synth->fps);
    }
    std::fprintf(stderr, "hv demo: 4/4 running %s: fly-around, point clouds, space-time slice\n",
                 job.c_str());
    RunArgs r;
    r.job = job;
    r.set = {"root=" + *dir};
    r.mem = ingest->mem;
    r.summary = *dir + "/job-summary.json";
    *rc = run_job_command(r);
    if (*rc != 0) return;
    std::printf("\ncapture:         %s\n", capture.path.c_str());
    std::printf("store:           %s\n", store_dir.c_str());
    std::printf("fly-around:      %s/renders/flyaround/frame-####.exr|png\n", dir->c_str());
    if (std::filesystem::exists(*dir + "/renders/flyaround/frame.mp4")) {
      std::printf("video:           %s/renders/flyaround/frame.mp4\n", dir->c_str());
    }
    std::printf("point clouds:    %s/renders/points/frame-####.ply\n", dir->c_str());
    std::printf(
        "cutout:          %s/renders/cutout/frame-####.exr|png (graph-cut selection 'figure')\n",
        dir->c_str());
    std::printf("space-time:      %s/renders/spacetime-slice.exr|png\n", dir->c_str());
    std::printf("summaries:       %s, %s\n", a.summary.c_str(), r.summary.c_str());
  });
}

}  // namespace hv::cli
