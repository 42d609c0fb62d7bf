#pragma once
// A job operator, internal to jobs/: one file each under jobs/operators/, registered in
// one closed list (jobs/operators/operators.h). An operator declares its options (bound
// to the ops/ or render/ options struct they set, jobs/src/option_binding.h, so a
// default is written once), checks a step before anything runs, declares its phase and
// runs. The runner plans, journals and executes by phase; it never compares an
// operator's name.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "ingest/capture.h"
#include "jobs/job.h"
#include "jobs/runner.h"
#include "ops/slice.h"
#include "store/store.h"

namespace hv {

class CutSessions;

// An operator's working memory for its units, kept across the units of a run (fresh
// buffers would fault their pages in again every frame); Operator::new_scratch makes it.
struct UnitScratch {
  virtual ~UnitScratch() = default;
};

enum class OperatorPhase {
  kStoreWrite,  // changes the store: runs once, in job order, before any output, as one
                // store transaction (a failed or killed step leaves the store as it was)
  kSlice,       // sets the hyperslice that later steps work on
  kPerFrame,    // one unit per output frame of the slice in force (one unit in all when
                // the slice does not depend on the output frame)
};

// What check_inputs() sees: the job's inputs, and what earlier steps made.
struct CheckContext {
  const Store* store = nullptr;
  const Capture* capture = nullptr;  // null: the job has no job.capture
  int first = 0, last = 0;           // the job's frames
  int shards = 1;
  std::set<std::string> selections;  // the store's, plus those earlier steps make
  const JobStep* slice = nullptr;    // the slice step in force, if any
  const std::vector<JobStep>* steps =
      nullptr;  // the whole job (a stroke painted on a render step's view)
};

// What a store-writing step gets: the store, open as its writer. The step writes its
// change as one transaction (the runner has set the commit's note).
struct WriteContext {
  Store* store = nullptr;
  Env* env = nullptr;      // every other file the step touches (a clipboard store)
  size_t cache_bytes = 0;  // the store's tile cache
  size_t mem_bytes = 0;    // the job's whole budget (--mem)
  const Capture* capture = nullptr;
  int first = 0, last = 0;                      // the job's frames
  const std::vector<JobStep>* steps = nullptr;  // the whole job
  // How far the step is (`phase` names the part: "reading", "cutting", "moving"), `done`
  // of `total` `unit`s; called serially (from one thread at a time). Empty: nobody listens.
  std::function<void(const std::string& phase, long done, long total, const std::string& unit)>
      progress;
  // Whether the run was asked to stop (RunOptions::cancelled): a long step may ask it
  // between its parts and return Status::busy, having written nothing. Empty: never.
  std::function<bool()> cancelled;
  // A front end's kept graph-cut session (RunOptions::cut_sessions); null: none.
  CutSessions* cut_sessions = nullptr;
};

// What a per-frame unit gets.
struct UnitContext {
  const Store* store = nullptr;
  // Objects after the store's own (Store::objects), for samples a caller made itself (an
  // edit's preview: the objects its Apply would add); null: none.
  const std::vector<Eigen::Matrix4d>* more_objects = nullptr;
  Env* env = nullptr;  // where outputs are published
  const Capture* capture = nullptr;
  const JobStep* slice = nullptr;  // the slice step in force
  bool per_frame_slice = true;     // the slice moves with the output frame
  int first = 0, last = 0;
  int frame = 0;                   // this unit's output frame
  UnitScratch* scratch = nullptr;  // the operator's own (new_scratch), kept across its units
  // Threads the unit may use for its own work: the run's, shared among the units in
  // flight (all of them when the budget lets one unit run at a time). Outputs do not
  // depend on it.
  int threads = 1;
};

struct UnitResult {
  std::vector<std::string> outputs;  // files written
  uint64_t fragments = 0;            // splat-pixel evaluations
  std::optional<uint64_t> samples;   // the samples it used, where not all it was given (a cutout)
};

// What a step's after-frames work gets (e.g. encoding a video of the frames).
struct FinishContext {
  Env* env = nullptr;  // where outputs are published
  const JobStep* slice = nullptr;
  bool per_frame_slice = true;
  int first = 0, last = 0;
  double fps = 25;
  int shards = 1;
};

// The user error "file:line:col: step N (op) option 'o': message".
Status step_error(const JobStep& step, const std::string& option, const std::string& message);
// A failure of a step's work, in context: an error in what the option gave (invalid
// argument, not found) names the option; a store, I/O, busy or memory error names only
// the step, keeps its class (exit code) and says nothing of the option.
Status step_status(const JobStep& step, const std::string& option, const Status& s);

class Operator {
 public:
  virtual ~Operator() = default;
  // Name, help and options, set by the operator's constructor.
  const OperatorSpec& spec() const { return spec_; }
  virtual OperatorPhase phase() const = 0;

  // Checks that need neither the store nor the capture (parse_job calls it).
  virtual Status check_step(const JobStep&) const { return Status::ok(); }
  // Checks against the store and the capture, in job order, before anything runs. A
  // step that makes a selection adds its name to ctx->selections.
  virtual Status check_inputs(const JobStep&, CheckContext*) const { return Status::ok(); }

  // kStoreWrite: the change, as one store transaction. report->samples etc. as it likes.
  virtual Status write_store(const JobStep&, const WriteContext&, StepReport*) const {
    return Status::invalid_argument("not a store-writing operator");
  }

  // kSlice: whether the slice moves with the output frame, and the slice for a frame.
  virtual bool per_frame(const JobStep&) const { return true; }
  virtual Hyperslice slice(const JobStep&, int, double, const Capture*) const { return {}; }

  // kPerFrame: the named selection the unit reads ("" = every sample), the memory a unit
  // needs beyond its slice samples (an image), and the unit itself.
  virtual std::string reads_selection(const JobStep&) const { return ""; }
  virtual size_t work_bytes(const JobStep&, const Capture*) const { return 0; }
  // The unit's memory per slice sample beyond the sample itself (a render's projection).
  virtual size_t work_bytes_per_sample(const JobStep&) const { return 0; }
  // Working memory its units reuse (counted in work_bytes); null: none.
  virtual std::unique_ptr<UnitScratch> new_scratch() const { return nullptr; }
  virtual Status run_unit(const JobStep&, const UnitContext&, const std::vector<SliceSample>&,
                          UnitResult*) const {
    return Status::invalid_argument("not a per-frame operator");
  }
  // kPerFrame: the files the unit at `frame` writes, and those after_frames writes (an
  // MP4). The runner checks them all before anything runs: none inside a store, no two
  // the same file (jobs/src/output_paths.h).
  virtual std::vector<std::string> output_files(const JobStep&, int /*frame*/) const { return {}; }
  virtual std::vector<std::string> finish_files(const JobStep&) const { return {}; }
  // The camera a step views through at output `frame` of a job over frames [first, last],
  // for strokes painted on its view (and any front end showing it): false for a step that
  // views through none, or through one known only from its slice (a render's "auto").
  // `capture` holds the job's capture cameras (null: none).
  virtual bool view(const JobStep&, const Capture* /*capture*/, int /*first*/, int /*last*/,
                    int /*frame*/, Camera* /*out*/) const {
    return false;
  }
  // Whether view() answers for this step (checked before the capture is at hand).
  virtual bool has_view(const JobStep&) const { return false; }
  // The stores the step reads or writes besides the job's own (a paste's `from`).
  virtual std::vector<std::string> other_stores(const JobStep&) const { return {}; }
  // After every unit of the step succeeded (unsharded runs only).
  virtual Status after_frames(const JobStep&, const FinishContext&, StepReport*) const {
    return Status::ok();
  }

 protected:
  OperatorSpec spec_;
};

// The closed list of operators (jobs/operators/operators.cpp), in `hv ops` order.
const std::vector<const Operator*>& operators();
const Operator* find_operator_impl(const std::string& name);

}  // namespace hv
