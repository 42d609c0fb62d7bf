// hv demo --shot: the compositing shot of the paper's Fig. 10-12 from nothing: two
// synthetic captures (the room and the lounge, with the props), both ingested, then the
// example jobs docs/examples/select-figure.toml and fig10-12.toml.
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "ingest/synth/props.h"
#include "ingest/synth/synth.h"
#include "jobs/cli/commands.h"
#include "jobs/cli/example_jobs.h"

namespace hv::cli {
namespace {

// Synthesises one capture into dir/name and ingests it into dir/name.hv (from scratch).
int capture_and_ingest(const std::string& dir, const std::string& name, const SynthOptions& synth,
                       const IngestArgs& ingest, int step) {
  const std::string cap = dir + "/" + name, store = dir + "/" + name + ".hv";
  std::error_code ec;
  std::filesystem::remove_all(store, ec);
  std::fprintf(
      stderr,
      "hv demo: %d/5 synthesising the %s (%d cameras x %d frames) into %s, ingesting into %s\n",
      step, name.c_str(), synth.cameras, synth.frames, cap.c_str(), store.c_str());
  Capture capture;
  Status s = synthesise(synth, cap, &capture);
  if (!s.is_ok()) return report_error("demo", s);
  IngestArgs a = ingest;
  a.manifest = capture.path;
  a.store = store;
  a.summary = dir + "/" + name + "-ingest-summary.json";
  a.quiet = true;
  return run_ingest(a);
}

int run_example(const std::string& dir, const std::string& file, const char* text,
                std::vector<std::string> set, const std::string& mem, int step, const char* what) {
  const std::string job = dir + "/" + file;
  {
    std::ofstream f(job);
    f << text;
    if (!f) return report_error("demo", Status::io_error(job + ": cannot write"));
  }
  std::fprintf(stderr, "hv demo: %d/5 running %s: %s\n", step, job.c_str(), what);
  RunArgs r;
  r.job = job;
  r.set = std::move(set);
  r.mem = mem;
  r.summary = dir + "/" + std::filesystem::path(file).stem().string() + "-summary.json";
  return run_job_command(r);
}

}  // namespace

int run_demo_shot(const std::string& dir, const SynthOptions& synth, const IngestArgs& ingest) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  SynthOptions room = synth, lounge = synth;
  room.scene = SynthScene::kRoom;
  lounge.scene = SynthScene::kLounge;
  if (int rc = capture_and_ingest(dir, "room", room, ingest, 1)) return rc;
  if (int rc = capture_and_ingest(dir, "lounge", lounge, ingest, 2)) return rc;
  std::fprintf(stderr,
               "hv demo: 3/5 writing the props (teapot, poster, clip) into %s/lounge/props\n",
               dir.c_str());
  SynthProps props;
  Status s = write_synth_props(dir + "/lounge/props", &props);
  if (!s.is_ok()) return report_error("demo", s);
  if (int rc =
          run_example(dir, "select-figure.toml", kSelectFigureJob, {"store=" + dir + "/room.hv"},
                      ingest.mem, 4, "the room's walking figure by 4D graph cut")) {
    return rc;
  }
  const std::string out = dir + "/shot";
  std::filesystem::remove_all(out, ec);
  if (int rc =
          run_example(dir, "fig10-12.toml", kFig10To12Job,
                      {"room=" + dir + "/room.hv", "store=" + dir + "/lounge.hv",
                       "props=" + dir + "/lounge/props", "out=" + out},
                      ingest.mem, 5, "paste, clone, poster, video, teapot, shadows, camera path")) {
    return rc;
  }
  char frame[32];
  std::snprintf(frame, sizeof(frame), "/shot-%04d.png", synth.frames / 2);
  std::printf("\nstores:          %s/room.hv, %s/lounge.hv (hv log %s/lounge.hv: the edits)\n",
              dir.c_str(), dir.c_str(), dir.c_str());
  std::printf("shot:            %s/shot-####.exr|png (EXR: RGBA, Z, id, shadow)\n", out.c_str());
  std::printf("a frame:         %s%s\n", out.c_str(), frame);
  if (std::filesystem::exists(out + "/shot.mp4"))
    std::printf("video:           %s/shot.mp4\n", out.c_str());
  std::printf("jobs:            %s/select-figure.toml, %s/fig10-12.toml\n", dir.c_str(),
              dir.c_str());
  return 0;
}

}  // namespace hv::cli
