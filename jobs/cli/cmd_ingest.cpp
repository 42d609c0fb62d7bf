// hv ingest: capture manifest -> spacetime tile store.
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>

#include "jobs/cli/commands.h"
#include "jobs/src/output_paths.h"
#include "jobs/system/progress.h"
#include "jobs/system/resources.h"

namespace hv::cli {

int run_ingest(const IngestArgs& a) {
  const char* cmd = "ingest";
  IngestOptions opt = a.options;
  if (!parse_grazing(a.grazing, &opt.backproject.grazing)) {
    return report_error(
        cmd, Status::invalid_argument("--grazing '" + a.grazing + "' (known: clamp, drop)"));
  }
  Status s = parse_bytes(a.mem, &opt.mem_bytes);
  if (!s.is_ok()) return report_error(cmd, s.with_context("--mem"));
  Capture capture;
  s = load_capture(a.manifest, &capture);
  if (!s.is_ok()) return report_error(cmd, s);

  // Report bad input before the store is touched: every file present, right size and depth.
  s = check_capture_files(capture, capture.first_frame, capture.last_frame);
  if (!s.is_ok()) return report_error(cmd, s);

  // The summary may not land in the store it describes (docs/reliability.md).
  if (!a.summary.empty()) {
    s = OutputPaths({a.store}).claim({a.summary, "--summary"});
    if (!s.is_ok()) return report_error(cmd, s);
  }

  Env* env = Env::posix();
  std::unique_ptr<Store> store;
  // The ingest itself does not read tiles back, so the store's cache gets a token share.
  const size_t cache_bytes = 1 << 20;
  const bool created = !Store::exists(env, a.store);
  if (!created) {
    s = Store::open(env, a.store, OpenMode::kWriter, cache_bytes, &store);
    if (!s.is_ok()) return report_error(cmd, s);
    if (a.discard_pending && store->pending_txn()) {
      s = store->abort_txn();
      if (!s.is_ok()) return report_error(cmd, s);
      std::fprintf(stderr, "hv ingest: discarded the unfinished transaction of %s\n",
                   a.store.c_str());
    }
  } else {
    if (opt.resume && !a.quiet) {
      std::fprintf(stderr,
                   "hv ingest: nothing to resume (no store at %s yet); starting the ingest\n",
                   a.store.c_str());
    }
    StoreOptions so = store_options_for(capture, a.cell_m);
    so.grid.cell_frames = a.cell_frames;
    so.zstd_level = a.zstd_level;
    if (!parse_codec(a.codec, &so.codec)) {
      return report_error(cmd, Status::invalid_argument("--codec '" + a.codec +
                                                        "' (known: zstd, zstd-q16, lossy)"));
    }
    s = Store::create(env, a.store, so, cache_bytes, &store);
    if (!s.is_ok()) return report_error(cmd, s);
  }

  Progress bar("ingest", a.quiet);
  opt.on_progress = [&](const IngestProgress& p) {
    char detail[96];
    std::snprintf(detail, sizeof(detail), "frames, %.1fM surfels, %.1f s", p.surfels / 1e6,
                  p.seconds);
    bar.update(p.frames_done, p.frames_total, detail);
  };
  IngestReport report;
  s = ingest_capture(capture, store.get(), opt, &report);
  if (s.is_ok() && report.already_complete && !a.quiet) {
    std::fprintf(stderr, "hv ingest: %s already holds this whole ingest; nothing to resume\n",
                 a.store.c_str());
  }
  if (s.is_ok() && report.nothing_to_resume && !created && !a.quiet) {
    std::fprintf(stderr, "hv ingest: %s has no unfinished ingest to resume; started this one\n",
                 a.store.c_str());
  }
  if (!s.is_ok()) {
    // One line (docs/cli.md): the error, then what is kept and how to go on.
    if (store->pending_txn()) {
      s = s.with_note("the store still reads as before this run; " +
                      std::to_string(store->pending_txn()->frames_done.size()) +
                      " frames are checkpointed: " +
                      (s.is_io_error() ? "free space or fix the disk" : "fix the input") +
                      ", then rerun with --resume to continue");
    }
    bar.interrupt();
    return report_error(cmd, s);
  }
  const StoreSummary sum = store->summary();
  char detail[160];
  std::snprintf(detail, sizeof(detail), "%d frames (%d resumed), %llu surfels, %.2f s, %.1f Mpx/s",
                report.frames_ingested, report.frames_resumed,
                static_cast<unsigned long long>(report.surfels_written), report.seconds,
                report.seconds > 0 ? report.backproject.pixels / report.seconds / 1e6 : 0.0);
  bar.finish(detail);
  if (!a.summary.empty()) {
    nlohmann::json j = nlohmann::json::parse(report.to_json());
    j["peak_rss_bytes"] = peak_rss_bytes();
    j["mem_bytes"] = opt.mem_bytes;
    j["store"] = nlohmann::json::parse(summary_json(sum));
    std::ofstream f(a.summary);
    f << j.dump(2) << "\n";
    if (!f) return report_error(cmd, Status::io_error(a.summary + ": cannot write summary"));
  }
  return 0;
}

void add_ingest(CLI::App& app, int* rc) {
  auto* cmd =
      app.add_subcommand("ingest", "Back-project a capture into hypersurfels in a tile store");
  auto a = std::make_shared<IngestArgs>();
  cmd->add_option("MANIFEST", a->manifest, "Capture manifest (docs/format/capture.md)")->required();
  cmd->add_option("STORE", a->store, "Store folder (created if absent)")->required();
  cmd->add_option("--mem", a->mem, "Memory budget for frames in flight (e.g. 512M, 2G)")
      ->capture_default_str();
  cmd->add_option("--threads", a->options.threads, "Worker threads (0: all cores)")
      ->check(CLI::Range(0, 4096))
      ->capture_default_str();
  cmd->add_flag("--resume", a->options.resume,
                "Continue the store's unfinished ingest of this capture");
  cmd->add_flag("--discard-pending", a->discard_pending,
                "Drop the store's unfinished transaction first");
  cmd->add_option("--cell-size", a->cell_m, "New store: tile edge in metres")
      ->capture_default_str();
  cmd->add_option("--cell-frames", a->cell_frames, "New store: frames per tile")
      ->capture_default_str();
  cmd->add_option("--codec", a->codec,
                  "New store: tile codec: zstd (lossless), zstd-q16 (16-bit positions) or lossy "
                  "(about half the bytes; docs/format/store.md)")
      ->capture_default_str();
  cmd->add_option("--zstd-level", a->zstd_level, "New store: zstd level (1 fastest; 3+ smaller)")
      ->capture_default_str();
  cmd->add_option("--checkpoint-frames", a->options.checkpoint_frames,
                  "Make progress durable every N frames")
      ->capture_default_str();
  cmd->add_option("--discontinuity", a->options.backproject.discontinuity,
                  "Relative depth jump that separates surfaces")
      ->capture_default_str();
  cmd->add_option("--max-grazing", a->options.backproject.max_grazing_deg,
                  "Surfaces seen at more than this angle, degrees, are turned to it (or dropped: "
                  "--grazing drop)")
      ->capture_default_str();
  cmd->add_option("--grazing", a->grazing,
                  "Steeper surfaces: clamp (keep them, footprint limited to the angle; "
                  "docs/ingest.md) or drop")
      ->capture_default_str()
      ->check(CLI::IsMember(
          std::vector<std::string>{grazing_name(BackprojectOptions::Grazing::kClamp),
                                   grazing_name(BackprojectOptions::Grazing::kDrop)}));
  cmd->add_option("--slope-window", a->options.backproject.slope_window,
                  "Pixels each side that depth slopes (normals) are fitted over; 0: 6 for 8-bit "
                  "depth, else 1")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--merge-voxel", a->options.merge_voxel_m,
                  "Cross-camera redundancy reduction voxel, metres (0: off)")
      ->capture_default_str();
  cmd->add_option("--merge-normal", a->options.merge_normal_deg,
                  "Normal tolerance of a merge cluster, degrees")
      ->capture_default_str();
  cmd->add_option("--outlier-radius", a->options.outlier_radius_m,
                  "Outlier removal radius, metres (0: off)")
      ->capture_default_str();
  cmd->add_option("--outlier-min", a->options.outlier_min_neighbours,
                  "Neighbours needed within the radius")
      ->capture_default_str();
  cmd->add_option("--summary", a->summary,
                  "Write a JSON summary (counts, timings, peak RSS) to this file");
  cmd->add_flag("-q,--quiet", a->quiet, "No progress output");
  cmd->callback([=] { *rc = run_ingest(*a); });
}

}  // namespace hv::cli
