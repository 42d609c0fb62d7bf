// hv demo: the main job on its embedded default footage (synthesise, ingest, summarise).
#include <cstdio>
#include <filesystem>

#include "ingest/synth/synth.h"
#include "jobs/cli/commands.h"

namespace hv::cli {

void add_demo(CLI::App& app, int* rc) {
  auto* cmd = app.add_subcommand("demo", "End-to-end run on synthetic footage: synth -> ingest -> info");
  auto dir = std::make_shared<std::string>("hv-demo");
  auto synth = std::make_shared<SynthOptions>();
  auto ingest = std::make_shared<IngestArgs>();
  ingest->options.merge_voxel_m = 0.01;
  cmd->add_option("--dir", *dir, "Working folder (capture/ and store/ are written inside)")->capture_default_str();
  cmd->add_option("--frames", synth->frames, "Frames to synthesise")->capture_default_str();
  cmd->add_option("--cameras", synth->cameras, "Cameras")->capture_default_str();
  cmd->add_option("--width", synth->width, "Image width")->capture_default_str();
  cmd->add_option("--height", synth->height, "Image height")->capture_default_str();
  cmd->add_option("--mem", ingest->mem, "Memory budget")->capture_default_str();
  cmd->add_option("--merge-voxel", ingest->options.merge_voxel_m, "Redundancy reduction voxel, metres")
      ->capture_default_str();
  cmd->callback([=] {
    const std::string cap_dir = *dir + "/capture", store_dir = *dir + "/store";
    std::error_code ec;
    std::filesystem::create_directories(*dir, ec);
    std::filesystem::remove_all(store_dir, ec);  // the demo always starts from scratch
    std::fprintf(stderr, "hv demo: 1/3 synthesising %d cameras x %d frames into %s\n", synth->cameras,
                 synth->frames, cap_dir.c_str());
    Capture capture;
    Status s = synthesise(*synth, cap_dir, &capture);
    if (!s.is_ok()) {
      *rc = report_error("demo", s);
      return;
    }
    std::fprintf(stderr, "hv demo: 2/3 ingesting into %s\n", store_dir.c_str());
    IngestArgs a = *ingest;
    a.manifest = capture.path;
    a.store = store_dir;
    a.summary = *dir + "/ingest-summary.json";
    *rc = run_ingest(a);
    if (*rc != 0) return;
    std::fprintf(stderr, "hv demo: 3/3 store summary (also: hv info %s --json)\n", store_dir.c_str());
    *rc = print_info(store_dir, false);
    std::printf("capture:         %s\nsummary:         %s\n", capture.path.c_str(), a.summary.c_str());
  });
}

}  // namespace hv::cli
