// The streaming ingest pipeline: serial frame source -> parallel per-frame work ->
// serial, in-order store writer (store/base/ordered_pipeline.h). A failing frame records
// the first error and stops the source; no exception leaves a stage.
#include <oneapi/tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <mutex>
#include <nlohmann/json.hpp>
#include <numeric>
#include <unordered_map>

#include "ingest/ingest.h"
#include "store/base/ordered_pipeline.h"

namespace hv {
namespace {

using json = nlohmann::json;

// Bytes per pixel of one frame in flight, measured (docs/PERFORMANCE.md "Memory"):
// the back-projected samples (68), their sort keys (20), the encoded tiles (~45), one
// camera's decoded images (11, plus the decoder's own buffers) and allocator slack.
constexpr size_t kBytesPerPixelInFlight = 256;

struct FrameWork {
  int frame = 0;
  Status status;
  std::vector<EncodedBlock> blocks;
  BackprojectStats bp;
  CleanupStats cleanup;
  uint64_t surfels = 0;
};

}  // namespace

Status backproject_camera_frame(const Capture& capture, int camera, int frame,
                                const BackprojectOptions& options, std::vector<Hypersurfel>* out,
                                BackprojectStats* stats) {
  const CaptureCamera& cc = capture.cameras[camera];
  FrameImages images;
  HV_RETURN_IF_ERROR(load_camera_frame(capture, camera, frame, &images));
  apply_colour_balance(cc, &images);
  BackprojectOptions bo = options;
  if (bo.slope_window <= 0) {
    bo.slope_window = default_slope_window(cc.encoding.kind == DepthEncoding::Kind::kMsrInverse8);
  }
  backproject_view(cc.camera, static_cast<uint16_t>(camera), images, cc.encoding.world_z,
                   static_cast<float>(frame / capture.fps), bo, out, stats);
  return Status::ok();
}

StoreOptions store_options_for(const Capture& capture, double cell_metres) {
  StoreOptions so;
  so.grid.cell_size = cell_metres * capture.units_per_metre;
  so.grid.fps = capture.fps;
  so.units_per_metre = capture.units_per_metre;
  return so;
}

namespace {

void process_frame(const Capture& capture, const Store& store, const IngestOptions& opt,
                   FrameWork* work) {
  const int frame = work->frame;
  size_t pixels = 0;
  for (const CaptureCamera& cc : capture.cameras) {
    pixels += static_cast<size_t>(cc.camera.width) * cc.camera.height;
  }
  std::vector<Hypersurfel> samples;
  samples.reserve(pixels);  // one allocation: growing would briefly hold two copies
  const uint64_t frame_id = provenance_id(static_cast<uint64_t>(frame), 0, 0);
  for (size_t c = 0; c < capture.cameras.size(); ++c) {
    const size_t first = samples.size();
    work->status = backproject_camera_frame(capture, static_cast<int>(c), frame, opt.backproject,
                                            &samples, &work->bp);
    if (!work->status.is_ok()) return;
    for (size_t i = first; i < samples.size(); ++i) samples[i].id |= frame_id;
  }
  const double upm = capture.units_per_metre;
  reduce_redundancy(&samples, opt.merge_voxel_m * upm, opt.merge_normal_deg, &work->cleanup);
  remove_outliers(&samples, opt.outlier_radius_m * upm, opt.outlier_min_neighbours, &work->cleanup);
  work->surfels = samples.size();

  // Bin into tiles, tiles in key order and pixel order inside each (deterministic): a
  // counting sort over the frame's few hundred tiles (neighbouring pixels mostly share a
  // tile, so the map is rarely asked). Each tile is gathered into a small buffer and
  // encoded, so the frame is never held twice.
  const Grid& grid = store.options().grid;
  std::unordered_map<TileKey, uint32_t, TileKeyHash> bucket_of;
  std::vector<TileKey> keys;  // by bucket
  std::vector<uint32_t> bucket(samples.size()), count;
  TileKey last;
  uint32_t last_bucket = UINT32_MAX;
  for (uint32_t i = 0; i < samples.size(); ++i) {
    const TileKey k = grid.key_of(samples[i].position, samples[i].t);
    if (last_bucket == UINT32_MAX || k != last) {
      auto [it, added] = bucket_of.try_emplace(k, static_cast<uint32_t>(keys.size()));
      if (added) keys.push_back(k), count.push_back(0);
      last = k, last_bucket = it->second;
    }
    bucket[i] = last_bucket;
    ++count[last_bucket];
  }
  std::vector<uint32_t> by_key(keys.size());  // buckets in key order
  std::iota(by_key.begin(), by_key.end(), uint32_t{0});
  std::sort(by_key.begin(), by_key.end(),
            [&](uint32_t a, uint32_t b) { return keys[a] < keys[b]; });
  std::vector<uint32_t> start(keys.size());
  uint32_t at = 0;
  for (uint32_t b : by_key) start[b] = at, at += count[b];
  std::vector<uint32_t> order(samples.size());
  for (uint32_t i = 0; i < samples.size(); ++i) order[start[bucket[i]]++] = i;
  std::vector<Camera> rig;  // the tile codec predicts tangents from each sample's camera
  for (const CaptureCamera& cc : capture.cameras) rig.push_back(cc.camera);
  std::vector<Hypersurfel> tile;
  size_t a = 0;
  for (uint32_t b : by_key) {
    tile.clear();
    // The frame's samples are read out of order (a tile's pixels are runs of its rows):
    // each one's two cache lines are asked for a few samples ahead.
    constexpr uint32_t kAhead = 8;
    for (uint32_t j = 0; j < count[b]; ++j) {
      if (j + kAhead < count[b]) {
        const char* ahead = reinterpret_cast<const char*>(&samples[order[a + j + kAhead]]);
        __builtin_prefetch(ahead);
        __builtin_prefetch(ahead + sizeof(Hypersurfel) - 1);
      }
      tile.push_back(samples[order[a + j]]);
    }
    work->blocks.push_back(encode_tile_block(grid, store.options().codec,
                                             store.options().zstd_level, keys[b], tile.data(),
                                             tile.size(), rig));
    a += count[b];
  }
}

std::string options_digest(const IngestOptions& o) {
  json j = {{"discontinuity", o.backproject.discontinuity},
            {"max_grazing_deg", o.backproject.max_grazing_deg},
            {"slope_window", o.backproject.slope_window},
            {"merge_voxel_m", o.merge_voxel_m},
            {"merge_normal_deg", o.merge_normal_deg},
            {"outlier_radius_m", o.outlier_radius_m},
            {"outlier_min_neighbours", o.outlier_min_neighbours}};
  // Only for clamp (the default since 2026-12-21), so an ingest begun by an hv that had
  // no such option, which dropped them, is still resumed with --grazing drop.
  if (o.backproject.grazing == BackprojectOptions::Grazing::kClamp) j["grazing"] = "clamp";
  return j.dump();
}

}  // namespace

size_t frame_working_set_bytes(const Capture& capture) {
  size_t pixels = 0;
  for (const CaptureCamera& cc : capture.cameras) {
    pixels += static_cast<size_t>(cc.camera.width) * cc.camera.height;
  }
  return pixels * kBytesPerPixelInFlight;
}

std::string IngestReport::to_json() const {
  json j = {{"frames_total", frames_total},
            {"frames_resumed", frames_resumed},
            {"already_complete", already_complete},
            {"frames_ingested", frames_ingested},
            {"frames_in_flight", frames_in_flight},
            {"frame_working_set_bytes", frame_bytes},
            {"pixels", backproject.pixels},
            {"holes", backproject.holes},
            {"rejected_discontinuity", backproject.rejected_discontinuity},
            {"rejected_grazing", backproject.rejected_grazing},
            {"clamped_grazing", backproject.clamped_grazing},
            {"boundary", backproject.boundary},
            {"backprojected", backproject.surfels},
            {"merged_away", cleanup.merged_away},
            {"outliers_removed", cleanup.outliers_removed},
            {"surfels_written", surfels_written},
            {"blocks_written", blocks_written},
            {"bytes_written", bytes_written},
            {"seconds", seconds},
            {"pixels_per_second", seconds > 0 ? backproject.pixels / seconds : 0.0}};
  return j.dump(2);
}

namespace {

// What an ingest transaction records: its input's fingerprint, the capture and its frames.
std::string meta_of(const Capture& capture, const std::string& fingerprint) {
  json meta = {{"fingerprint", fingerprint},
               {"capture", capture.path},
               {"frames", {capture.first_frame, capture.last_frame}}};
  return meta.dump();
}

// Whether the store's history holds a committed ingest of exactly this input, whose
// frames the store still holds.
bool finished_ingest_of(const Store& store, const std::string& fingerprint,
                        const Capture& capture) {
  bool found = false;
  for (const StoreVersion& v : store.history()) {
    if (v.kind != "ingest") continue;
    const json note = json::parse(v.note, nullptr, false);
    if (note.is_object() && note.value("fingerprint", std::string()) == fingerprint) found = true;
  }
  if (!found) return false;
  const StoreSummary sum = store.summary();
  for (int f = capture.first_frame; f <= capture.last_frame; ++f) {
    if (!sum.frames.count(f)) return false;
  }
  return true;
}

}  // namespace

Status ingest_capture(const Capture& capture, Store* store, const IngestOptions& opt,
                      IngestReport* report) {
  const auto start = std::chrono::steady_clock::now();
  *report = IngestReport{};
  report->frames_total = capture.frame_count();
  if (opt.checkpoint_frames <= 0) {
    return Status::invalid_argument("--checkpoint-frames must be > 0");
  }
  if (std::abs(store->options().grid.fps - capture.fps) > 1e-9) {
    return Status::invalid_argument(capture.path + ": capture is " + std::to_string(capture.fps) +
                                    " fps but store " + store->path() + " is " +
                                    std::to_string(store->options().grid.fps) + " fps");
  }

  // Which frames to do.
  // Resume must continue with the same input and the same options, or the result would mix.
  const std::string fingerprint = capture.fingerprint() + "/" + options_digest(opt);
  std::vector<int> todo;
  const PendingTxn* pending = store->pending_txn();
  std::set<int32_t> done;
  if (opt.resume && !pending && finished_ingest_of(*store, fingerprint, capture)) {
    // This very ingest committed already (a failed fsync after its commit record, or a
    // resume run twice): there is nothing to do.
    report->already_complete = true;
    report->frames_resumed = report->frames_total;
    return Status::ok();
  }
  if (opt.resume && !pending) {
    // Killed before its transaction began: there is nothing to resume, so start. (A store
    // that already holds these frames is refused below, as without --resume.)
    report->nothing_to_resume = true;
  } else if (opt.resume) {
    json meta = json::parse(pending->meta, nullptr, false);
    if (pending->kind != "ingest" || meta.is_discarded() ||
        meta.value("fingerprint", std::string()) != fingerprint) {
      return Status::invalid_argument(
          store->path() +
          ": the unfinished ingest is of another capture "
          "or other options (" +
          pending->meta +
          "); resume it with the "
          "same manifest and options (one without \"grazing\" among them "
          "dropped steep surfaces: --grazing drop), or run 'hv ingest "
          "--discard-pending'");
    }
    done = pending->frames_done;
  } else if (pending) {
    return Status::busy(
        store->path() + ": the store has an unfinished '" + pending->kind + "' (" +
        std::to_string(pending->frames_done.size()) +
        " frames done); pass --resume to continue it or --discard-pending to drop it");
  }
  const StoreSummary before = store->summary();
  for (int f = capture.first_frame; f <= capture.last_frame; ++f) {
    if (before.frames.count(f)) {
      return Status::invalid_argument(store->path() + ": already holds frame " + std::to_string(f) +
                                      " (ingesting it again would duplicate its samples)");
    }
    if (!done.count(f)) todo.push_back(f);
  }
  report->frames_resumed = static_cast<int>(done.size());

  // Memory budget -> frames in flight.
  const size_t per_frame = frame_working_set_bytes(capture);
  report->frame_bytes = per_frame;
  if (opt.mem_bytes < per_frame) {
    return Status::invalid_argument("--mem " + std::to_string(opt.mem_bytes) +
                                    " bytes is below one "
                                    "frame's working set of " +
                                    std::to_string(per_frame) + " bytes (" +
                                    std::to_string(capture.cameras.size()) +
                                    " cameras); raise --mem");
  }
  const int threads = opt.threads > 0 ? opt.threads : tbb::this_task_arena::max_concurrency();
  const size_t tokens =
      std::max<size_t>(1, std::min<size_t>(opt.mem_bytes / per_frame, 2 * threads));
  report->frames_in_flight = static_cast<int>(tokens);

  // Bad input is reported before any work: every file present, right size and bit depth.
  for (int f : todo) HV_RETURN_IF_ERROR(check_capture_files(capture, f, f));

  const std::string txn_meta = pending ? pending->meta : meta_of(capture, fingerprint);
  if (!pending) {  // a fresh ingest (a pending one without --resume was refused above)
    HV_RETURN_IF_ERROR(store->begin_txn("ingest", txn_meta));
  }
  // The rig goes with the store, so renders and screen tools need no capture file.
  std::vector<Camera> rig;
  for (const CaptureCamera& cc : capture.cameras) rig.push_back(cc.camera);
  HV_RETURN_IF_ERROR(store->set_rig(rig));

  std::vector<int32_t> batch;
  IngestProgress progress;
  progress.frames_total = static_cast<int>(todo.size());
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };

  using Work = std::shared_ptr<FrameWork>;
  OrderedPipeline<Work> pipe;
  pipe.tokens = tokens;
  pipe.threads = threads;
  pipe.make = [&](size_t i) {
    auto w = std::make_shared<FrameWork>();
    w->frame = todo[i];
    return w;
  };
  pipe.work = [&](Work& w) {
    process_frame(capture, *store, opt, w.get());
    return w->status;
  };
  pipe.label = [](const Work& w) { return "frame " + std::to_string(w->frame); };
  pipe.finish = [&](Work& w) {
    for (const EncodedBlock& block : w->blocks) {
      HV_RETURN_IF_ERROR(store->append_block(block));
      report->bytes_written += block.bytes.size();
    }
    report->backproject.add(w->bp);
    report->cleanup.add(w->cleanup);
    report->surfels_written += w->surfels;
    report->blocks_written += w->blocks.size();
    ++report->frames_ingested;
    batch.push_back(w->frame);
    const bool batch_end = (w->frame - capture.first_frame + 1) % opt.checkpoint_frames == 0 ||
                           w->frame == todo.back();
    if (batch_end) {
      json p = {{"frames_done", done.size() + report->frames_ingested}, {"last_frame", w->frame}};
      HV_RETURN_IF_ERROR(store->checkpoint(batch, p.dump()));
      batch.clear();
    }
    progress.frames_done = report->frames_ingested;
    progress.surfels = report->surfels_written;
    progress.seconds = elapsed();
    if (opt.on_progress) opt.on_progress(progress);
    return Status::ok();
  };
  const Status piped = run_ordered(todo.size(), pipe);
  report->seconds = elapsed();
  HV_RETURN_IF_ERROR(piped);
  // The commit records what it ingested, so a resume of a finished ingest knows it is done.
  store->set_commit_note(txn_meta);
  const Status committed = store->commit_txn();
  store->set_commit_note("");  // later transactions of this writer are not this ingest
  HV_RETURN_IF_ERROR(committed);
  report->seconds = elapsed();
  return Status::ok();
}

}  // namespace hv
