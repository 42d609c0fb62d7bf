#pragma once
// The job runner: executes a parsed job over a store, unit by unit (a unit is one output
// frame of one step), in a TBB pipeline: serial source -> parallel read-slice-and-render
// -> serial journal. The number of units in flight is bounded by the memory budget; the
// first error of any unit is kept, stops the source and is returned.
//
// Outputs are written atomically (temp + rename); each finished unit is appended to a
// journal and fsynced, so `resume` redoes only unfinished units. A shard i/N runs the
// frames [first + i*n/N, first + (i+1)*n/N) of every per-frame step (frame-independent
// steps run in shard 0); the shards' outputs together equal an unsharded run's, and a
// finalizing run merges their journals (docs/farm.md).

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "jobs/job.h"
#include "store/base/status.h"

namespace hv {

class Env;
class CutSessions;

struct RunOptions {
  // Every file the run touches through hv (the store, the journal, publishing outputs)
  // goes through this Env; null: the POSIX one. Tests inject faults and crashes here.
  Env* env = nullptr;
  size_t mem_bytes = size_t{1} << 30;
  int threads = 0;
  bool resume = false;
  int shard = 0, shards = 1;
  uint64_t version =
      0;  // read this earlier store version (jobs without store writes); 0: the latest
  std::string
      journal;  // "" = JOB[.VARIANT].journal (JOB[.VARIANT].shard-i-of-N.journal when sharded)
  // The caller's JSON summary file, if any: the runner does not write it, but checks it
  // with the outputs (not inside a store, not another output's file) before anything runs.
  std::string summary;
  // What else makes this run differ from another of the same job file (its --set values
  // and --frames, as text): runs that differ get their own default journal, named by a
  // hash of it, so two runs with different outputs do not refuse each other.
  std::string variant;
  // hv submit's tasks. writes_only: the store-writing steps alone (the farm's first task).
  // finalize_shards N > 0: after shards 0..N-1 of this job have run, check that their
  // journals hold every unit, merge them into the unsharded journal (an unsharded
  // --resume then does nothing) and do the after-frames work (the MP4). Sharded and
  // finalizing runs need the store-writing steps done already (by any run of this job).
  bool writes_only = false;
  int finalize_shards = 0;
  // Check everything a run checks and plan it (report's steps, units, what the journal
  // already lists, the largest unit's memory) without writing anything: no journal, no
  // store write, no output.
  bool dry_run = false;
  std::function<void(int done, int total)> on_progress;
  // Asked before each store-writing step and each unit: true stops the run, which returns
  // Busy "cancelled" (finished units stay journalled, so --resume goes on; a step that
  // had begun finishes, or leaves the store as it was). Empty: never.
  std::function<bool()> cancelled;
  // Progress inside a store-writing step, as the step reports it: `what` is "step N (op):
  // phase", then `done` of `total` `unit`s. Called serially, from one thread at a time.
  std::function<void(const std::string& what, long done, long total, const std::string& unit)>
      on_step_progress;
  // A front end's graph-cut session kept between its runs (jobs/operators/support/cut_sessions.h):
  // a cut that only changes the strokes of the one before refines its graph. Null: none.
  CutSessions* cut_sessions = nullptr;
};

struct StepReport {
  int index = 0;
  std::string op;
  int units = 0;         // this shard's units of the step
  int skipped = 0;       // already done (resume)
  uint64_t samples = 0;  // slice samples rendered or exported
  uint64_t tiles_read = 0;
  uint64_t fragments = 0;  // splat-pixel evaluations
  double seconds = 0;      // summed over units (parallel units overlap)
  std::string
      details;  // a JSON object of the operator's own figures ("": none), the summary's "details"
  std::vector<std::string> outputs;  // files written by this run
  std::string first_output;          // dry runs: the step's first output ("" if it writes none)
};

struct RunReport {
  std::vector<StepReport> steps;
  // A unit: one store-writing step, or one output frame of one step.
  int units_total = 0, units_done = 0, units_skipped = 0, units_in_flight = 0;
  size_t unit_bytes_max = 0;  // dry runs: the largest unit's estimated memory
  double seconds = 0;
  size_t peak_rss_bytes = 0;
  std::string journal;
  std::string to_json() const;
};

Status run_job(const Job& job, const RunOptions& options, RunReport* report);

}  // namespace hv
