// The job runner (jobs/runner.h).
#include "jobs/runner.h"

#include <oneapi/tbb/task_arena.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "ingest/capture.h"
#include "jobs/src/journal.h"
#include "jobs/src/operator.h"
#include "jobs/src/output_paths.h"
#include "jobs/src/rig_capture.h"
#include "jobs/system/resources.h"
#include "ops/ops.h"
#include "store/base/hash.h"
#include "store/base/log.h"
#include "store/base/ordered_pipeline.h"
#include "store/store.h"

namespace hv {
namespace {

using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

struct Unit {
  Unit(int step_, int slice_, int frame_) : step(step_), slice(slice_), frame(frame_) {}
  int step = 0;   // index into job.steps
  int slice = 0;  // index of the ops.slice step in force
  int frame = 0;
  // Results
  Status status;
  std::vector<std::string> outputs;
  uint64_t samples = 0, tiles_read = 0, fragments = 0;
  double seconds = 0;
};

std::string unit_key(int step, int frame) {
  return std::to_string(step) + ":" + std::to_string(frame);
}

Status ensure_parent(const std::string& path) {
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (parent.empty()) return Status::ok();
  std::error_code ec;
  std::filesystem::create_directories(parent, ec);
  if (ec)
    return Status::io_error(parent.string() + ": cannot create output folder: " + ec.message());
  return Status::ok();
}

class Runner {
 public:
  Runner(const Job& job, const RunOptions& opt, RunReport* report)
      : job_(job), opt_(opt), report_(report), env_(opt.env ? opt.env : Env::posix()) {}

  Status run() {
    const auto start = Clock::now();
    HV_RETURN_IF_ERROR(open_inputs());
    HV_RETURN_IF_ERROR(validate_against_inputs());
    if (opt_.dry_run) return dry_run();
    HV_RETURN_IF_ERROR(begin_journal());
    HV_RETURN_IF_ERROR(run_store_writes());
    if (!opt_.writes_only) {
      HV_RETURN_IF_ERROR(plan());
      HV_RETURN_IF_ERROR(open_journal());
      if (opt_.finalize_shards > 0) {
        HV_RETURN_IF_ERROR(merge_shard_journals());
      } else {
        HV_RETURN_IF_ERROR(execute());
      }
      HV_RETURN_IF_ERROR(finish_steps());
    }
    report_->seconds = std::chrono::duration<double>(Clock::now() - start).count();
    report_->peak_rss_bytes = peak_rss_bytes();
    return Status::ok();
  }

 private:
  Status open_inputs() {
    // The units in flight share three quarters of the budget (work_bytes()); the store's
    // cache gets the last quarter less a twentieth of the budget, kept for the allocator's
    // own slack (blocks it keeps after they are freed, per-thread arenas): a render of
    // every frame under --mem 56 MiB peaked within 0.1 MiB of the budget without it on a
    // loaded machine.
    cache_bytes_ = opt_.mem_bytes / 4 - opt_.mem_bytes / 20;
    Status s = opt_.version
                   ? Store::open_version(env_, job_.store, opt_.version, cache_bytes_, &store_)
                   : Store::open(env_, job_.store, OpenMode::kReadOnly, cache_bytes_, &store_);
    if (!s.is_ok())
      return s.with_context(job_.path + ": job.store" + (opt_.version ? " (--version)" : ""));
    if (!job_.capture.empty()) {
      s = load_capture(job_.capture, &capture_);
      if (!s.is_ok()) return s.with_context(job_.path + ": job.capture");
      have_capture_ = true;
    } else if (capture_from_rig(*store_, job_.store,
                                &capture_)) {  // the cameras the store recorded at ingest
      have_capture_ = true;
    }
    const StoreSummary sum = store_->summary();
    if (sum.frames.empty() &&
        sum.has_pending) {  // an ingest in progress (or killed): not the job's fault
      return Status::busy(job_.store +
                          ": the store holds no committed frames yet: an unfinished '" +
                          sum.pending.kind +
                          "' transaction is pending (another hv still writing it, or a killed "
                          "one to resume with hv ingest --resume)");
    }
    if (sum.frames.empty())
      return Status::invalid_argument(job_.store + ": the store holds no frames");
    first_ = job_.first_frame >= 0 ? job_.first_frame : *sum.frames.begin();
    last_ = job_.last_frame >= 0 ? job_.last_frame : *sum.frames.rbegin();
    if (job_.first_frame >= 0 && (first_ < *sum.frames.begin() || last_ > *sum.frames.rbegin())) {
      return Status::invalid_argument(
          job_.frames_loc.to_string() + ": job.frames [" + std::to_string(first_) + ", " +
          std::to_string(last_) + "] reaches beyond the store's frames " +
          std::to_string(*sum.frames.begin()) + ".." + std::to_string(*sum.frames.rbegin()));
    }
    fps_ = store_->options().grid.fps;
    return Status::ok();
  }

  const Capture* capture() const { return have_capture_ ? &capture_ : nullptr; }
  static const Operator& op_of(const JobStep& s) { return *find_operator_impl(s.op); }

  // Every step checked against the store and the capture, in job order, before anything
  // runs.
  Status validate_against_inputs() {
    CheckContext ctx;
    ctx.store = store_.get();
    ctx.capture = capture();
    ctx.first = first_;
    ctx.last = last_;
    ctx.shards = opt_.shards;
    ctx.steps = &job_.steps;
    for (const auto& [name, info] : store_->selections()) ctx.selections.insert(name);
    for (const JobStep& step : job_.steps) {
      const Operator& op = op_of(step);
      // One output per frame after a time slice: each needs its own name.
      for (const OptionSpec& o : op.spec().options) {
        if (!(o.frame_pattern && op.phase() == OperatorPhase::kPerFrame &&
              step.options.count(o.name) && op_of(*ctx.slice).per_frame(*ctx.slice) &&
              last_ > first_ && !has_frame_field(step.text(o.name)))) {
          continue;
        }
        const std::string& out = step.text(o.name);
        return Status::invalid_argument(
            step.where(o.name) + ": '" + (out.size() > 200 ? out.substr(0, 200) + "..." : out) +
            "' has no {frame} field, "
            "but the step writes one output per frame (" +
            std::to_string(last_ - first_ + 1) + " frames); add {frame} or {frame:04}");
      }
      HV_RETURN_IF_ERROR(op.check_inputs(step, &ctx));
      if (op.phase() == OperatorPhase::kSlice) ctx.slice = &step;
    }
    return check_output_paths();
  }

  // Every file the run writes besides the store, for every frame of the job (all shards'):
  // none inside a store the job reads or writes, no two the same (docs/reliability.md).
  Status check_output_paths() const {
    std::vector<std::string> stores = {job_.store};
    for (const JobStep& step : job_.steps) {
      for (const std::string& other : op_of(step).other_stores(step)) stores.push_back(other);
    }
    OutputPaths paths(stores);
    HV_RETURN_IF_ERROR(
        paths.claim({journal_path(), opt_.journal.empty() ? "the job's journal" : "--journal"}));
    HV_RETURN_IF_ERROR(paths.claim({opt_.summary, "--summary"}));
    const JobStep* slice = nullptr;
    for (const JobStep& step : job_.steps) {
      const Operator& op = op_of(step);
      if (op.phase() == OperatorPhase::kSlice) slice = &step;
      if (op.phase() != OperatorPhase::kPerFrame) continue;
      const bool per_frame = slice && op_of(*slice).per_frame(*slice);
      const std::string who =
          step.loc.to_string() + ": step " + std::to_string(step.index + 1) + " (" + step.op + ")";
      for (int f = first_; f <= (per_frame ? last_ : first_); ++f) {
        for (const std::string& file : op.output_files(step, f)) {
          HV_RETURN_IF_ERROR(
              paths.claim({file, who + " option 'output' at frame " + std::to_string(f)}));
        }
      }
      for (const std::string& file : op.finish_files(step)) {
        HV_RETURN_IF_ERROR(paths.claim({file, who + " option 'video'"}));
      }
    }
    return Status::ok();
  }

  // The first frame of shard i/N's range; shard i runs [shard_first(i), shard_first(i + 1)).
  int shard_first(int i, int n) const {
    return first_ + static_cast<int>(static_cast<long>(i) * (last_ - first_ + 1) / n);
  }

  Status plan() {
    int slice = -1;
    const int lo = shard_first(opt_.shard, opt_.shards),
              hi = shard_first(opt_.shard + 1, opt_.shards) - 1;
    for (const JobStep& step : job_.steps) {
      const Operator& op = op_of(step);
      if (op.phase() == OperatorPhase::kSlice) slice = step.index;
      if (op.phase() != OperatorPhase::kPerFrame) continue;  // store writes have run already
      StepReport sr;
      sr.index = step.index;
      sr.op = step.op;
      if (per_frame_slice(slice)) {
        for (int f = lo; f <= hi; ++f) units_.push_back(Unit{step.index, slice, f});
        sr.units = std::max(0, hi - lo + 1);
      } else if (opt_.shard == 0) {
        units_.push_back(Unit{step.index, slice, first_});
        sr.units = 1;
      }
      report_->steps.push_back(sr);
    }
    report_->units_total += static_cast<int>(units_.size());  // after the store writes' units
    return Status::ok();
  }

  // The frame of a step's first planned unit (this shard's first), or the job's first.
  int per_frame_unit_frame(int step) const {
    for (const Unit& u : units_) {
      if (u.step == step) return u.frame;
    }
    return first_;
  }

  bool per_frame_slice(int slice) const {
    return op_of(job_.steps[slice]).per_frame(job_.steps[slice]);
  }

  std::string journal_stem() const { return Journal::stem(job_.path, job_.text, opt_.variant); }
  std::string shard_journal(int shard, int shards) const {
    return Journal::shard_path(journal_stem(), shard, shards);
  }
  std::string journal_path() const {
    if (!opt_.journal.empty()) return opt_.journal;
    if (opt_.shards > 1) return shard_journal(opt_.shard, opt_.shards);
    return journal_stem() + ".journal";
  }

  // The journal's first line names this run (store-writing steps record it with their
  // versions, so --resume knows which it already committed); it is written and synced
  // before anything else happens. A finalizing run continues the journal the farm's
  // store-writing task began.
  Status begin_journal() {
    report_->journal = journal_path();
    HV_RETURN_IF_ERROR(
        journal_.begin(env_, report_->journal, opt_.resume || opt_.finalize_shards > 0, job_.text));
    run_id_ = journal_.run_id();
    return Status::ok();
  }

  // The header of shard i/N's journal (written after the store writes): the job text, the
  // store version its frames read and the shard.
  std::string journal_header(int shard, int shards) const {
    const StoreSummary sum = store_->summary();
    return "# hv job journal " +
           fnv1a_hex(job_.text + "|" + std::to_string(sum.hypersurfels) + "|" +
                     std::to_string(sum.blocks) + "|v" + std::to_string(sum.viewing) + "|" +
                     std::to_string(shard) + "/" + std::to_string(shards));
  }

  Status open_journal() { return journal_.open(journal_header(opt_.shard, opt_.shards), &done_); }

  // Store-writing steps run first, in job order, through one writer; each is one store
  // transaction whose commit note names the job, this run and the step. On --resume a
  // step whose note the store's history holds is done already and is skipped. The
  // writer then becomes the reader of the version they made.
  Status run_store_writes() {
    std::vector<const JobStep*> writes;
    for (const JobStep& s : job_.steps) {
      if (op_of(s).phase() == OperatorPhase::kStoreWrite) writes.push_back(&s);
    }
    if (writes.empty()) return Status::ok();
    if (opt_.shards > 1 || opt_.finalize_shards > 0) return check_store_writes_done(writes);
    if (opt_.version) {
      const JobStep& w = *writes.front();
      return Status::invalid_argument(
          w.loc.to_string() + ": step " + std::to_string(w.index + 1) + " (" + w.op +
          ") writes the store, and --version reads an earlier version read-only; "
          "make it the latest first (hv revert " +
          job_.store + " " + std::to_string(opt_.version) + ")");
    }
    store_.reset();
    std::unique_ptr<Store> writer;
    HV_RETURN_IF_ERROR(Store::open(env_, job_.store, OpenMode::kWriter, cache_bytes_, &writer));
    std::set<std::string> done;
    for (const StoreVersion& v : writer->history()) done.insert(v.note);
    WriteContext ctx;
    ctx.store = writer.get();
    ctx.env = env_;
    ctx.cache_bytes = cache_bytes_;
    ctx.mem_bytes = opt_.mem_bytes;
    ctx.capture = capture();
    ctx.first = first_;
    ctx.last = last_;
    ctx.steps = &job_.steps;
    ctx.cancelled = opt_.cancelled;
    ctx.cut_sessions = opt_.cut_sessions;
    for (const JobStep* s : writes) {
      if (opt_.cancelled && opt_.cancelled())
        return Status::busy("cancelled before step " + std::to_string(s->index + 1));
      const auto t0 = Clock::now();
      StepReport sr;
      sr.index = s->index;
      sr.op = s->op;
      sr.units = 1;
      const std::string note = step_note(*s);
      ++report_->units_total;
      if (opt_.resume && done.count(note)) {
        sr.skipped = 1;
        ++report_->units_skipped;
        spdlog::info("step {} ({}): committed by an earlier run of this job, skipped", s->index + 1,
                     s->op);
      } else {
        writer->set_commit_note(note);
        ctx.progress = nullptr;
        if (opt_.on_step_progress) {
          const std::string what = "step " + std::to_string(s->index + 1) + " (" + s->op + ")";
          ctx.progress = [this, what](const std::string& phase, long done, long total,
                                      const std::string& unit) {
            opt_.on_step_progress(what + ": " + phase, done, total, unit);
          };
        }
        Status ws;  // under --threads, like the per-frame work
        tbb::task_arena arena(opt_.threads > 0 ? opt_.threads
                                               : tbb::this_task_arena::max_concurrency());
        arena.execute([&] { ws = op_of(*s).write_store(*s, ctx, &sr); });
        HV_RETURN_IF_ERROR(ws);
        ++report_->units_done;
        if (sr.seconds == 0) sr.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
        spdlog::info("step {} ({}): store version {}, {} samples, {} tiles read, {:.2f} s",
                     s->index + 1, s->op, writer->version(), sr.samples, sr.tiles_read, sr.seconds);
      }
      report_->steps.push_back(sr);
    }
    // The later steps read the version the writes made, without reopening.
    HV_RETURN_IF_ERROR(writer->release_writer());
    store_ = std::move(writer);
    // Without job.frames the job renders the store's frames as its edits left them (a
    // time shift may have extended them).
    const StoreSummary sum = store_->summary();
    if (job_.first_frame < 0 && !sum.frames.empty()) {
      first_ = *sum.frames.begin();
      last_ = *sum.frames.rbegin();
    }
    return Status::ok();
  }

  // --dry-run: the plan against the store as it is now (store-writing steps are listed,
  // not run, so a later step's frames are the store's current ones), the units the
  // journal already lists, and the largest unit's memory against --mem.
  Status dry_run() {
    report_->journal = journal_path();
    std::set<std::string> done_notes;
    for (const StoreVersion& v : store_->history()) done_notes.insert(v.note);
    Journal::Lines j;
    if (env_->file_exists(report_->journal))
      HV_RETURN_IF_ERROR(Journal::read(env_, report_->journal, &j));
    run_id_ = j.run_id();
    if (j.header == journal_header(opt_.shard, opt_.shards))
      done_.insert(j.units.begin(), j.units.end());
    for (const JobStep& s : job_.steps) {
      if (op_of(s).phase() != OperatorPhase::kStoreWrite) continue;
      report_write_step(s, !run_id_.empty() && done_notes.count(step_note(s)));
    }
    HV_RETURN_IF_ERROR(plan());
    for (StepReport& sr : report_->steps) {
      const JobStep& s = job_.steps[sr.index];
      // This shard's first output (a per-frame step's units start at its first frame).
      const int f = per_frame_unit_frame(sr.index);
      const std::vector<std::string> files = op_of(s).output_files(s, f);
      if (op_of(s).phase() == OperatorPhase::kPerFrame && !files.empty() && sr.units > 0)
        sr.first_output = files.front();
    }
    for (const Unit& u : units_) {
      if (done_.count(unit_key(u.step, u.frame))) {
        ++report_->units_skipped;
        step_report(u.step).skipped++;
      }
    }
    const Unit* worst =
        largest_unit(units_.begin(), units_.end(), [](const Unit& u) { return &u; });
    if (!worst) return Status::ok();
    report_->unit_bytes_max = unit_bytes(*worst);
    return check_unit_budget(*worst);
  }

  // The report of a store-writing step that is not run here: done already, or (a dry run)
  // still to do.
  void report_write_step(const JobStep& s, bool done) {
    StepReport sr;
    sr.index = s.index;
    sr.op = s.op;
    sr.units = 1;
    sr.skipped = done ? 1 : 0;
    ++report_->units_total;
    report_->units_skipped += sr.skipped;
    report_->steps.push_back(sr);
  }

  // One unit of `worst` bytes must fit the budget --mem leaves for work.
  Status check_unit_budget(const Unit& u) const {
    const size_t budget = work_bytes();
    const size_t worst = unit_bytes(u);
    if (worst <= budget) return Status::ok();
    const JobStep& s = job_.steps[u.step];
    // The smallest --mem that fits it: a quarter goes to the cache.
    const size_t need =
        (worst + (worst + 2) / 3 + (size_t{1} << 20) - 1) & ~((size_t{1} << 20) - 1);
    return Status::invalid_argument(
        s.loc.to_string() + ": step " + std::to_string(s.index + 1) + " (" + s.op + "): --mem " +
        format_bytes(opt_.mem_bytes) + " leaves " + format_bytes(budget) +
        " for work, but its output for frame " + std::to_string(u.frame) + " needs up to " +
        format_bytes(worst) + "; raise --mem (to at least " + format_bytes(need) + ")");
  }

  // The unit needing the most memory of a range (null if empty).
  template <class It, class Get>
  const Unit* largest_unit(It begin, It end, Get get) const {
    const Unit* worst = nullptr;
    size_t most = 0;
    for (It it = begin; it != end; ++it) {
      const Unit* u = get(*it);
      const size_t b = unit_bytes(*u);
      if (!worst || b > most) worst = u, most = b;
    }
    return worst;
  }

  // A sharded or finalizing run reads the store and never writes it (shards run at once):
  // each store-writing step must have committed already, in any run of this job (a
  // version whose note names this job file, step, operator and options).
  Status check_store_writes_done(const std::vector<const JobStep*>& writes) {
    std::set<std::string> done;
    for (const StoreVersion& v : store_->history()) {
      json note = json::parse(v.note, nullptr, false);
      if (!note.is_object() || !note.contains("run")) continue;
      note.erase("run");
      done.insert(note.dump());
    }
    for (const JobStep* s : writes) {
      json note = json::parse(step_note(*s));
      note.erase("run");
      if (!done.count(note.dump())) {
        return Status::invalid_argument(s->where("op") + ": step " + std::to_string(s->index + 1) +
                                        " (" + s->op +
                                        ") changes the store and "
                                        "has not run yet; shards only read it: run 'hv run " +
                                        job_.path +
                                        " --writes-only' (with the same "
                                        "--set values) first, or let 'hv submit' plan it");
      }
      report_write_step(*s, true);
    }
    return Status::ok();
  }

  // --finalize N: the union of shards 0..N-1's journals must hold every unit of the
  // unsharded plan; the units not yet in this journal are appended to it (and synced).
  Status merge_shard_journals() {
    const int n = opt_.finalize_shards;
    std::set<std::string> merged;
    for (int i = 0; i < n; ++i) {
      const std::string path = shard_journal(i, n);
      if (!env_->file_exists(path)) {
        return Status::invalid_argument(path + ": no journal of shard " + std::to_string(i) + "/" +
                                        std::to_string(n) + ": it has not run; run it (hv run " +
                                        job_.path + " --shard " + std::to_string(i) + "/" +
                                        std::to_string(n) + " --resume), then finalize");
      }
      Journal::Lines j;
      HV_RETURN_IF_ERROR(Journal::read(env_, path, &j));
      if (j.header != journal_header(i, n)) {
        return Status::invalid_argument(
            path + ": shard " + std::to_string(i) + "/" + std::to_string(n) +
            " ran another version of the job or the store (or has not begun its "
            "frames); rerun it, then finalize");
      }
      merged.insert(j.units.begin(), j.units.end());
    }
    std::string missing;
    int missing_count = 0;
    for (const Unit& u : units_) {
      const std::string key = unit_key(u.step, u.frame);
      if (merged.count(key) || done_.count(key)) continue;
      if (missing_count++ == 0) {
        int owner = 0;  // the shard whose range holds the frame
        while (owner + 1 < n && u.frame >= shard_first(owner + 1, n)) ++owner;
        missing = "shard " + std::to_string(owner) + "/" + std::to_string(n) +
                  " has not finished step " + std::to_string(u.step + 1) + " (" +
                  job_.steps[u.step].op + ") frame " + std::to_string(u.frame);
      }
    }
    if (missing_count > 0) {
      return Status::invalid_argument(
          journal_stem() + ".shard-*-of-" + std::to_string(n) + ".journal: " + missing +
          (missing_count > 1 ? " (and " + std::to_string(missing_count - 1) + " more units)" : "") +
          "; rerun the unfinished shards with --resume, then finalize");
    }
    std::vector<std::string> added;
    for (const Unit& u : units_) {
      const std::string key = unit_key(u.step, u.frame);
      ++report_->units_skipped;
      step_report(u.step).skipped++;
      if (done_.insert(key).second) added.push_back(key);
    }
    return journal_.append_all(added);
  }

  // What `hv log` shows of the version a step makes: the job, this run (the journal's
  // run id, so a resumed run finds its own steps), the step and its options as written.
  std::string step_note(const JobStep& s) const {
    json options = json::object();
    for (const auto& [name, v] : s.options) {
      if (!v.set) continue;
      switch (v.type) {
        case OptionType::kBool:
          options[name] = v.b;
          break;
        case OptionType::kInt:
          options[name] = v.i;
          break;
        case OptionType::kDouble:
          options[name] = v.d;
          break;
        case OptionType::kString:
          options[name] = v.s;
          break;
        case OptionType::kVector:
          options[name] = v.v;
          break;
        case OptionType::kKeyframes:
          options[name] = json::array();
          for (const JobKeyframe& k : v.keys) {
            options[name].push_back(
                {{"frame", k.frame}, {"position", k.position}, {"look_at", k.look_at}});
          }
          break;
        case OptionType::kStrokes:
          options[name] = json::array();
          for (const JobStroke& k : v.strokes) {
            json t = {{"frame", k.frame}, {"points", k.points}};
            if (k.view)
              t["view"] = k.view;
            else
              t["camera"] = k.camera;
            options[name].push_back(t);
          }
          break;
      }
    }
    return json{{"job", job_.path},
                {"run", run_id_},
                {"step", s.index + 1},
                {"op", s.op},
                {"options", options}}
        .dump();
  }

  // The selection bits a step's slice keeps (0: every sample); a selection the store lacks is an
  // error.
  Status mask_of(const JobStep& s, uint32_t* mask) const {
    *mask = 0;
    const std::string name = op_of(s).reads_selection(s);
    return name.empty() ? Status::ok() : selection_mask(*store_, name, mask);
  }

  Hyperslice slice_for(int slice_step, int frame) const {
    const JobStep& s = job_.steps[slice_step];
    return op_of(s).slice(s, frame, fps_, capture());
  }

  void process(Unit* u) const {
    const auto t0 = Clock::now();
    const JobStep& step = job_.steps[u->step];
    UnitBuffers buffer(this);
    std::vector<SliceSample>& samples = buffer.b.samples;
    SliceStats ss;
    uint32_t mask = 0;
    u->status = mask_of(step, &mask);
    if (u->status.is_ok())
      u->status = read_slice(*store_, slice_for(u->slice, u->frame), mask, &samples, &ss);
    if (!u->status.is_ok()) return;
    u->samples = samples.size();
    u->tiles_read = ss.tiles_read;
    for (const std::string& file : op_of(step).output_files(step, u->frame)) {
      u->status = ensure_parent(file);
      if (!u->status.is_ok()) return;
    }
    UnitContext ctx;
    ctx.store = store_.get();
    ctx.env = env_;
    ctx.capture = capture();
    ctx.slice = &job_.steps[u->slice];
    ctx.per_frame_slice = per_frame_slice(u->slice);
    ctx.first = first_;
    ctx.last = last_;
    ctx.frame = u->frame;
    auto [at, fresh] = buffer.b.scratch.try_emplace(&op_of(step));
    if (fresh) at->second = op_of(step).new_scratch();
    ctx.scratch = at->second.get();
    ctx.threads = unit_threads_;
    UnitResult r;
    u->status = op_of(step).run_unit(step, ctx, samples, &r);
    u->outputs = std::move(r.outputs);
    u->fragments = r.fragments;
    if (r.samples) u->samples = *r.samples;
    u->seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  }

  // Upper bound of one unit's memory: the samples of the blocks its slice meets (a block
  // is one frame of one tile for ingested footage), the decoded tiles pinned while they
  // are read (a batch read in parallel, or one tile), and what the operator needs besides
  // (an image).
  size_t unit_bytes(const Unit& u) const {
    const Hyperslice slice = slice_for(u.slice, u.frame);
    uint64_t largest_tile = 0;
    const uint64_t samples =
        samples_in_blocks_met(*store_, slice, slice_candidate_tiles(*store_, slice), &largest_tile);
    const JobStep& step = job_.steps[u.step];
    const Operator& op = op_of(step);
    return samples * (sizeof(SliceSample) + op.work_bytes_per_sample(step)) +
           largest_tile * sizeof(Hypersurfel) + kSliceReadBatchBytes +
           op.work_bytes(step, capture());
  }

  Status execute() {
    std::vector<Unit*> todo;
    for (Unit& u : units_) {
      if (done_.count(unit_key(u.step, u.frame))) {
        ++report_->units_skipped;
        step_report(u.step).skipped++;
      } else {
        todo.push_back(&u);
      }
    }
    const Unit* largest = largest_unit(todo.begin(), todo.end(), [](Unit* u) { return u; });
    if (largest) HV_RETURN_IF_ERROR(check_unit_budget(*largest));
    const size_t worst = std::max<size_t>(1, largest ? unit_bytes(*largest) : 1);
    const size_t budget = work_bytes();
    const int threads = opt_.threads > 0 ? opt_.threads : tbb::this_task_arena::max_concurrency();
    const size_t tokens = std::max<size_t>(1, std::min<size_t>(budget / worst, 2 * threads));
    report_->units_in_flight = static_cast<int>(tokens);
    unit_threads_ = std::max(1, threads / static_cast<int>(tokens));
    spdlog::info("{} units to run ({} done already, in {}), {} in flight, {:.1f} MiB each at most",
                 todo.size(), report_->units_skipped, report_->journal, tokens, worst / 1048576.0);
    int finished = 0;
    auto where = [&](const Unit* u) {
      return "step " + std::to_string(u->step + 1) + " (" + job_.steps[u->step].op + ") frame " +
             std::to_string(u->frame);
    };
    OrderedPipeline<Unit*> pipe;
    pipe.tokens = tokens;
    pipe.threads = threads;
    pipe.make = [&](size_t i) { return todo[i]; };
    pipe.work = [&](Unit*& u) {
      if (opt_.cancelled && opt_.cancelled())
        return Status::busy("cancelled").with_context(where(u));
      process(u);
      return u->status.with_context(where(u));
    };
    pipe.label = [&](Unit* const& u) { return where(u); };
    pipe.finish = [&](Unit*& u) {
      HV_RETURN_IF_ERROR(journal_.append(unit_key(u->step, u->frame)).with_context(where(u)));
      spdlog::debug("step {} ({}) frame {}: {} samples, {} tiles read, {:.3f} s", u->step + 1,
                    job_.steps[u->step].op, u->frame, u->samples, u->tiles_read, u->seconds);
      StepReport& sr = step_report(u->step);
      sr.samples += u->samples;
      sr.tiles_read += u->tiles_read;
      sr.fragments += u->fragments;
      sr.seconds += u->seconds;
      sr.outputs.insert(sr.outputs.end(), u->outputs.begin(), u->outputs.end());
      ++report_->units_done;
      ++finished;
      if (opt_.on_progress) opt_.on_progress(finished, static_cast<int>(todo.size()));
      return Status::ok();
    };
    return run_ordered(todo.size(), pipe);
  }

  StepReport& step_report(int step) {
    for (StepReport& s : report_->steps) {
      if (s.index == step) return s;
    }
    return report_->steps.front();
  }

  // After-frames work (an MP4 of the frames), unsharded runs only.
  Status finish_steps() {
    for (const JobStep& s : job_.steps) {
      const Operator& op = op_of(s);
      if (op.phase() != OperatorPhase::kPerFrame) continue;
      FinishContext ctx;
      int slice = 0;
      for (const JobStep& t : job_.steps) {
        if (t.index >= s.index) break;
        if (op_of(t).phase() == OperatorPhase::kSlice) slice = t.index;
      }
      ctx.env = env_;
      ctx.slice = &job_.steps[slice];
      ctx.per_frame_slice = per_frame_slice(slice);
      ctx.first = first_;
      ctx.last = last_;
      ctx.fps = fps_;
      ctx.shards = opt_.shards;
      HV_RETURN_IF_ERROR(op.after_frames(s, ctx, &step_report(s.index)));
    }
    return Status::ok();
  }

  // A unit's slice samples and the renderer's working memory, in buffers of the units
  // before it: fresh ones faulted in their pages again every frame, which cost more than
  // reading the slice from cached tiles (docs/PERFORMANCE.md, "Slices"). At most the units
  // in flight hold one set each, so the pool never holds more than the budget counts for
  // them (unit_bytes).
  struct Buffers {
    std::vector<SliceSample> samples;
    std::map<const Operator*, std::unique_ptr<UnitScratch>>
        scratch;  // each operator's (new_scratch)
  };
  struct UnitBuffers {
    explicit UnitBuffers(const Runner* r) : runner(r) {
      std::lock_guard<std::mutex> lock(r->buffers_mu_);
      if (!r->buffers_.empty()) {
        b = std::move(r->buffers_.back());
        r->buffers_.pop_back();
      }
    }
    ~UnitBuffers() {
      b.samples.clear();
      std::lock_guard<std::mutex> lock(runner->buffers_mu_);
      runner->buffers_.push_back(std::move(b));
    }
    const Runner* runner;
    Buffers b;
  };
  mutable std::mutex buffers_mu_;
  mutable std::vector<Buffers> buffers_;

  const Job& job_;
  const RunOptions& opt_;
  RunReport* report_;
  Env* env_;
  std::unique_ptr<Store> store_;
  Capture capture_;
  bool have_capture_ = false;
  size_t cache_bytes_ = 0;
  // What the units in flight may use together: three quarters of --mem.
  size_t work_bytes() const { return opt_.mem_bytes - opt_.mem_bytes / 4; }
  int unit_threads_ = 1;  // a unit's share of the threads (UnitContext::threads)
  int first_ = 0, last_ = 0;
  double fps_ = 25;
  std::vector<Unit> units_;
  std::set<std::string> done_;
  Journal journal_;
  std::string run_id_;  // the journal's, or (a dry run) the one a journal there names
};

}  // namespace

std::string RunReport::to_json() const {
  json j;
  j["units_total"] = units_total;
  j["units_done"] = units_done;
  j["units_skipped"] = units_skipped;
  j["units_in_flight"] = units_in_flight;
  j["seconds"] = seconds;
  j["peak_rss_bytes"] = peak_rss_bytes;
  j["journal"] = journal;
  j["steps"] = json::array();
  for (const StepReport& s : steps) {
    j["steps"].push_back({{"step", s.index + 1},
                          {"op", s.op},
                          {"units", s.units},
                          {"skipped", s.skipped},
                          {"samples", s.samples},
                          {"tiles_read", s.tiles_read},
                          {"fragments", s.fragments},
                          {"seconds", s.seconds},
                          {"outputs", s.outputs.size()}});
    if (!s.details.empty()) j["steps"].back()["details"] = json::parse(s.details);
  }
  return j.dump(2);
}

Status run_job(const Job& job, const RunOptions& options, RunReport* report) {
  *report = RunReport{};
  if (options.shards < 1 || options.shard < 0 || options.shard >= options.shards) {
    return Status::invalid_argument("--shard must be i/N with 0 <= i < N");
  }
  if ((options.writes_only || options.finalize_shards > 0) && options.shards > 1) {
    return Status::invalid_argument(
        "--writes-only and --finalize are runs of the whole job: no --shard");
  }
  if (options.writes_only && options.finalize_shards > 0) {
    return Status::invalid_argument("--writes-only and --finalize are separate tasks; give one");
  }
  Runner r(job, options, report);
  return r.run();
}

}  // namespace hv
