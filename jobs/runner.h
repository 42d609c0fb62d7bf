#pragma once
// The job runner: executes a parsed job over a store, unit by unit (a unit is one output
// frame of one step), in a TBB pipeline: serial source -> parallel read-slice-and-render
// -> serial journal. The number of units in flight is bounded by the memory budget; the
// first error of any unit is kept, stops the source and is returned.
//
// Outputs are written atomically (temp + rename); each finished unit is appended to a
// journal and fsynced, so `resume` redoes only unfinished units. A shard i/N runs the
// frames [first + i*n/N, first + (i+1)*n/N) of every per-frame step (frame-independent
// steps run in shard 0); the shards' outputs together equal an unsharded run's.

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "jobs/job.h"
#include "store/status.h"

namespace hv {

struct RunOptions {
  size_t mem_bytes = size_t{1} << 30;
  int threads = 0;
  bool resume = false;
  int shard = 0, shards = 1;
  uint64_t version = 0;  // read this earlier store version (jobs without store writes); 0: the latest
  std::string journal;  // "" = JOB.journal (JOB.shard-i-of-N.journal when sharded)
  std::function<void(int done, int total)> on_progress;
};

struct StepReport {
  int index = 0;
  std::string op;
  int units = 0;          // this shard's units of the step
  int skipped = 0;        // already done (resume)
  uint64_t samples = 0;   // slice samples rendered or exported
  uint64_t tiles_read = 0;
  uint64_t fragments = 0; // splat-pixel evaluations
  double seconds = 0;     // summed over units (parallel units overlap)
  int windows = 0;        // ops.select.graphcut: temporal windows the cut took
  std::vector<std::string> outputs;  // files written by this run
};

struct RunReport {
  std::vector<StepReport> steps;
  int units_total = 0, units_done = 0, units_skipped = 0, units_in_flight = 0;
  double seconds = 0;
  size_t peak_rss_bytes = 0;
  std::string journal;
  std::string to_json() const;
};

Status run_job(const Job& job, const RunOptions& options, RunReport* report);

}  // namespace hv
