#pragma once
// ingest/: calibrated depth + colour footage in, hypersurfels in the tile store out.
// This is the stage's public header; other stages include only this.
//
// ingest_capture() streams frames through a TBB pipeline (serial read -> parallel
// back-project, clean, bin and encode -> serial write), with at most as many frames in
// flight as the memory budget allows. All of it happens inside one store transaction,
// checkpointed every few frames: a failed or killed ingest leaves the store reading as
// it did, and IngestOptions::resume continues it.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>

#include "ingest/backproject.h"
#include "ingest/capture.h"
#include "ingest/cleanup.h"
#include "ingest/colour_balance.h"
#include "ingest/frame_images.h"
#include "ingest/msr_import.h"
#include "store/model/camera.h"
#include "store/store.h"

namespace hv {

struct IngestProgress {
  int frames_done = 0;   // in this run
  int frames_total = 0;  // to do in this run
  uint64_t surfels = 0;
  double seconds = 0;
};

struct IngestOptions {
  size_t mem_bytes = size_t{1} << 30;  // budget for frames in flight (see docs/ingest.md)
  int threads = 0;                     // 0: all cores
  int checkpoint_frames = 8;           // durable progress every this many frames
  bool resume = false;                 // continue the store's unfinished ingest
  BackprojectOptions backproject;
  double merge_voxel_m = 0.0;  // cross-camera redundancy reduction voxel, 0 = off
  double merge_normal_deg = 30.0;
  double outlier_radius_m = 0.0;  // outlier removal radius, 0 = off
  int outlier_min_neighbours = 4;
  std::function<void(const IngestProgress&)> on_progress;  // called from the writer stage
};

struct IngestReport {
  int frames_total = 0;            // frames in the capture
  int frames_resumed = 0;          // already done by an earlier, interrupted run
  bool nothing_to_resume = false;  // --resume, but the run was killed before its transaction began
  bool already_complete = false;   // --resume, but this ingest had committed already: nothing done
  int frames_ingested = 0;         // done by this run
  int frames_in_flight = 0;        // pipeline tokens the budget allowed
  size_t frame_bytes = 0;          // estimated working set of one frame
  BackprojectStats backproject;
  CleanupStats cleanup;
  uint64_t surfels_written = 0;
  uint64_t blocks_written = 0;
  uint64_t bytes_written = 0;
  double seconds = 0;
  std::string to_json() const;
};

// One camera's frame as ingest back-projects it: decoded, colour-balanced (the
// manifest's colour_gain / colour_offset), back-projected with `options` (a slope window
// of 0 chosen by the depth encoding), appended to *out. Ids hold camera and pixel; the
// caller adds the frame (provenance_id).
Status backproject_camera_frame(const Capture& capture, int camera, int frame,
                                const BackprojectOptions& options, std::vector<Hypersurfel>* out,
                                BackprojectStats* stats);

// The options of a new store for `capture`: its fps and units_per_metre, tiles
// `cell_metres` on a side (the rest StoreOptions' defaults).
constexpr double kDefaultCellMetres = 0.5;  // hv ingest --cell-size
StoreOptions store_options_for(const Capture& capture, double cell_metres = kDefaultCellMetres);

// Working-set estimate of one frame in flight (all cameras), in bytes.
size_t frame_working_set_bytes(const Capture& capture);

// Ingests `capture` into `store` (opened as writer). On any error the transaction stays
// pending and invisible; the message names the file, key or frame.
Status ingest_capture(const Capture& capture, Store* store, const IngestOptions& options,
                      IngestReport* report);

}  // namespace hv
