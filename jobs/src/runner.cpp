// The job runner (jobs/runner.h).
#include "jobs/runner.h"
#include "jobs/src/spawn.h"

#include <oneapi/tbb/parallel_pipeline.h>
#include <oneapi/tbb/task_arena.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>

#include "ingest/capture.h"
#include "jobs/resources.h"
#include "jobs/src/selection_steps.h"
#include "ops/ops.h"
#include "render/render.h"
#include "store/store.h"

namespace hv {
namespace {

using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

// Working set of a unit: per slice sample the sample, its projection (~48 B), its linear
// colour and bin entries; per output pixel the image (RGBA, Z, id) and the writers' rows.
constexpr size_t kBytesPerSliceSample = sizeof(SliceSample) + 72;
constexpr size_t kBytesPerPixel = 4 * 4 + 4 + 4 + 24;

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

std::string unit_key(int step, int frame) { return std::to_string(step) + ":" + std::to_string(frame); }

std::string fnv(const std::string& text) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : text) h = (h ^ c) * 1099511628211ull;
  char b[24];
  std::snprintf(b, sizeof(b), "%016llx", static_cast<unsigned long long>(h));
  return b;
}

// "a/b/frame-{frame:04}" -> printf-style "a/b/frame-%04d" for ffmpeg, and "a/b/frame" for
// the video's own name.
void video_names(const std::string& pattern, std::string* printf_pattern, std::string* stem) {
  const size_t p = pattern.find("{frame");
  const size_t e = p == std::string::npos ? p : pattern.find('}', p);
  if (p == std::string::npos || e == std::string::npos) {
    *printf_pattern = pattern;
    *stem = pattern;
    return;
  }
  const std::string spec = pattern.substr(p + 6, e - p - 6);
  const int width = spec.size() > 1 ? std::atoi(spec.c_str() + 1) : 0;
  auto literal = [](std::string t) {  // ffmpeg's image2 patterns take "%%" for a '%'
    for (size_t i = t.find('%'); i != std::string::npos; i = t.find('%', i + 2)) t.insert(i, 1, '%');
    return t;
  };
  *printf_pattern = literal(pattern.substr(0, p)) + (width ? "%0" + std::to_string(width) + "d" : "%d") +
                    literal(pattern.substr(e + 1));
  std::string s = pattern.substr(0, p);
  while (!s.empty() && (s.back() == '-' || s.back() == '_' || s.back() == '.')) s.pop_back();
  *stem = s + pattern.substr(e + 1);
}

Status ensure_parent(const std::string& path) {
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (parent.empty()) return Status::ok();
  std::error_code ec;
  std::filesystem::create_directories(parent, ec);
  if (ec) return Status::io_error(parent.string() + ": cannot create output folder: " + ec.message());
  return Status::ok();
}

class Runner {
 public:
  Runner(const Job& job, const RunOptions& opt, RunReport* report) : job_(job), opt_(opt), report_(report) {}

  Status run() {
    const auto start = Clock::now();
    HV_RETURN_IF_ERROR(open_inputs());
    HV_RETURN_IF_ERROR(validate_against_inputs());
    HV_RETURN_IF_ERROR(run_selections());
    HV_RETURN_IF_ERROR(plan());
    HV_RETURN_IF_ERROR(open_journal());
    HV_RETURN_IF_ERROR(execute());
    HV_RETURN_IF_ERROR(encode_videos());
    report_->seconds = std::chrono::duration<double>(Clock::now() - start).count();
    report_->peak_rss_bytes = peak_rss_bytes();
    return Status::ok();
  }

 private:
  Status open_inputs() {
    // The store's cache gets a quarter of the budget; units in flight share the rest.
    cache_bytes_ = opt_.mem_bytes / 4;
    Status s = Store::open(Env::posix(), job_.store, OpenMode::kReadOnly, cache_bytes_, &store_);
    if (!s.is_ok()) return s.with_context(job_.path + ": job.store");
    if (!job_.capture.empty()) {
      s = load_capture(job_.capture, &capture_);
      if (!s.is_ok()) return s.with_context(job_.path + ": job.capture");
      have_capture_ = true;
    }
    const StoreSummary sum = store_->summary();
    if (sum.frames.empty()) return Status::invalid_argument(job_.store + ": the store holds no frames");
    first_ = job_.first_frame >= 0 ? job_.first_frame : *sum.frames.begin();
    last_ = job_.last_frame >= 0 ? job_.last_frame : *sum.frames.rbegin();
    if (job_.first_frame >= 0 && (first_ < *sum.frames.begin() || last_ > *sum.frames.rbegin())) {
      return Status::invalid_argument(job_.frames_loc.to_string() + ": job.frames [" + std::to_string(first_) + ", " +
                                      std::to_string(last_) + "] reaches beyond the store's frames " +
                                      std::to_string(*sum.frames.begin()) + ".." +
                                      std::to_string(*sum.frames.rbegin()));
    }
    fps_ = store_->options().grid.fps;
    return Status::ok();
  }

  const Capture* capture() const { return have_capture_ ? &capture_ : nullptr; }
  Status need_camera(const JobStep& step, const std::string& option) const {
    return need_capture_camera(step, option, capture());
  }

  Status validate_against_inputs() {
    std::set<std::string> selections;
    for (const auto& [name, info] : store_->selections()) selections.insert(name);
    const JobStep* slice = nullptr;
    for (const JobStep& step : job_.steps) {
      if (step.op == "ops.slice") slice = &step;
      // One output per frame after a time slice: each needs its own name.
      if (slice && step.op != "ops.slice" && step.options.count("output") && slice->text("kind") == "time" &&
          last_ > first_ && !has_frame_field(step.text("output"))) {
        return Status::invalid_argument(step.where("output") + ": '" + step.text("output") + "' has no {frame} field, "
                                        "but the step writes one output per frame (" +
                                        std::to_string(last_ - first_ + 1) + " frames); add {frame} or {frame:04}");
      }
      if (step.op == "ops.select.graphcut" || step.op == "ops.select") {
        selections.insert(step.text("name"));
        if (opt_.shards > 1) {
          return Status::invalid_argument(step.where("name") + ": selection steps change the store, so a sharded "
                                          "run cannot hold them; run them once unsharded, then shard the rendering");
        }
        HV_RETURN_IF_ERROR(validate_selection_step(step, capture()));
        continue;
      }
      if ((step.op == "render.splat" || step.op == "export.points") && !step.text("selection").empty() &&
          !selections.count(step.text("selection"))) {
        return Status::invalid_argument(step.where("selection") + ": no selection '" + step.text("selection") +
                                        "' in the store or made by an earlier step");
      }
      if (step.op == "ops.slice" && step.text("kind") == "line") HV_RETURN_IF_ERROR(need_camera(step, "camera"));
      if (step.op == "render.splat") {
        const std::string& cam = step.text("camera");
        if (cam == "matrix") {
          Camera c = matrix_camera(step);
          Status v = c.validate(step.where("K"), step.where("world_to_camera"));
          if (!v.is_ok()) return v;
        } else if (cam != "orbit" && cam != "path" && cam != "auto") {
          HV_RETURN_IF_ERROR(need_camera(step, "camera"));
        }
      }
    }
    return Status::ok();
  }

  Status plan() {
    int slice = -1;
    const int n = last_ - first_ + 1;
    const int lo = first_ + static_cast<int>(static_cast<long>(opt_.shard) * n / opt_.shards);
    const int hi = first_ + static_cast<int>(static_cast<long>(opt_.shard + 1) * n / opt_.shards) - 1;
    for (const JobStep& step : job_.steps) {
      if (step.op == "ops.slice") {
        slice = step.index;
        continue;
      }
      if (step.op == "ops.select" || step.op == "ops.select.graphcut") continue;  // already run
      StepReport sr;
      sr.index = step.index;
      sr.op = step.op;
      const bool per_frame = job_.steps[slice].text("kind") == "time";
      if (per_frame) {
        for (int f = lo; f <= hi; ++f) units_.push_back(Unit{step.index, slice, f});
        sr.units = std::max(0, hi - lo + 1);
      } else if (opt_.shard == 0) {
        units_.push_back(Unit{step.index, slice, first_});
        sr.units = 1;
      }
      report_->steps.push_back(sr);
    }
    report_->units_total = static_cast<int>(units_.size());
    return Status::ok();
  }

  std::string journal_path() const {
    if (!opt_.journal.empty()) return opt_.journal;
    if (opt_.shards > 1) {
      return job_.path + ".shard-" + std::to_string(opt_.shard) + "-of-" + std::to_string(opt_.shards) + ".journal";
    }
    return job_.path + ".journal";
  }

  Status open_journal() {
    // The fingerprint covers the job text and the store's visible version.
    const StoreSummary sum = store_->summary();
    const std::string fp = fnv(job_.text + "|" + std::to_string(sum.hypersurfels) + "|" +
                               std::to_string(sum.blocks) + "|" + std::to_string(opt_.shard) + "/" +
                               std::to_string(opt_.shards));
    const std::string header = "# hv job journal " + fp;
    const std::string path = journal_path();
    report_->journal = path;
    Env* env = Env::posix();
    if (opt_.resume && env->file_exists(path)) {
      std::string text;
      HV_RETURN_IF_ERROR(env->read_file(path, &text));
      std::istringstream in(text);
      std::string line;
      std::getline(in, line);
      if (line != header) {
        return Status::invalid_argument(path + ": this journal belongs to another version of the job or the store; "
                                        "run without --resume to start over");
      }
      while (std::getline(in, line)) {
        if (!line.empty()) done_.insert(line);  // a torn last line simply does not match
      }
      HV_RETURN_IF_ERROR(env->new_writable_file(path, true, &journal_));
      return Status::ok();
    }
    HV_RETURN_IF_ERROR(env->new_writable_file(path, false, &journal_));
    HV_RETURN_IF_ERROR(journal_->append(header + "\n"));
    return journal_->sync();
  }

  // Selection steps run first, in order, each as the store's writer; the read-only store
  // is reopened after them.
  Status run_selections() {
    SelectionContext ctx;
    ctx.store = job_.store;
    ctx.cache_bytes = cache_bytes_;
    ctx.mem_bytes = opt_.mem_bytes;
    ctx.capture = capture();
    ctx.first = first_;
    ctx.last = last_;
    bool ran = false;
    for (const JobStep& s : job_.steps) {
      if (s.op != "ops.select" && s.op != "ops.select.graphcut") continue;
      if (!ran) store_.reset();
      ran = true;
      SelectionStepResult r;
      Status st = s.op == "ops.select" ? run_select_step(ctx, s, &r) : run_graphcut_step(ctx, s, &r);
      if (!st.is_ok()) return st;
      StepReport sr;
      sr.index = s.index;
      sr.op = s.op;
      sr.units = 1;
      sr.samples = r.select.selected;
      sr.tiles_read = r.select.tiles_visited;
      sr.seconds = r.cut.build_seconds + r.cut.solve_seconds;
      sr.windows = r.cut.windows;
      report_->steps.push_back(sr);
    }
    if (ran) HV_RETURN_IF_ERROR(Store::open(Env::posix(), job_.store, OpenMode::kReadOnly, cache_bytes_, &store_));
    return Status::ok();
  }

  uint32_t mask_of(const JobStep& s) const {
    uint32_t mask = 0;
    if (!s.text("selection").empty()) selection_mask(*store_, s.text("selection"), &mask);
    return mask;
  }

  Hyperslice slice_for(const JobStep& s, int frame) const {
    const std::string& kind = s.text("kind");
    if (kind == "time") {
      return Hyperslice::time_range(frame + static_cast<int>(s.integer("in")),
                                    frame + static_cast<int>(s.integer("out")), fps_);
    }
    if (kind == "hyperplane") {
      const auto& n = s.vec("normal");
      return Hyperslice::hyperplane(Eigen::Vector4d(n[0], n[1], n[2], n[3]), s.number("offset"),
                                    s.number("thickness"), s.number("time_scale")).value();
    }
    const Camera* cam = capture_.camera(s.text("camera"));
    const auto& a = s.vec("from");
    const auto& b = s.vec("to");
    return Hyperslice::from_screen_line(*cam, Eigen::Vector2d(a[0], a[1]), Eigen::Vector2d(b[0], b[1]),
                                        s.number("thickness"), s.number("time_scale")).value();
  }

  Status check_slices() const {
    for (const JobStep& s : job_.steps) {
      if (s.op != "ops.slice") continue;
      const std::string& kind = s.text("kind");
      if (kind == "hyperplane") {
        const auto& n = s.vec("normal");
        auto r = Hyperslice::hyperplane(Eigen::Vector4d(n[0], n[1], n[2], n[3]), s.number("offset"),
                                        s.number("thickness"), s.number("time_scale"));
        if (!r.is_ok()) return Status::invalid_argument(s.where("normal") + ": " + r.status().message());
      } else if (kind == "line") {
        const auto& a = s.vec("from");
        const auto& b = s.vec("to");
        auto r = Hyperslice::from_screen_line(*capture_.camera(s.text("camera")), Eigen::Vector2d(a[0], a[1]),
                                              Eigen::Vector2d(b[0], b[1]), s.number("thickness"), s.number("time_scale"));
        if (!r.is_ok()) return Status::invalid_argument(s.where("from") + ": " + r.status().message());
      }
    }
    return Status::ok();
  }

  static Camera matrix_camera(const JobStep& s) {
    const auto& k = s.vec("K");
    const auto& p = s.vec("world_to_camera");
    Camera c;
    c.name = "matrix";
    c.width = s.integer("width") > 0 ? static_cast<int>(s.integer("width")) : 640;
    c.height = s.integer("height") > 0 ? static_cast<int>(s.integer("height")) : 480;
    for (int i = 0; i < 9; ++i) c.K(i / 3, i % 3) = k[i];
    for (int i = 0; i < 12; ++i) {
      if (i % 4 == 3) {
        c.t(i / 4) = p[i];
      } else {
        c.R(i / 4, i % 4) = p[i];
      }
    }
    return c;
  }

  Camera render_camera(const JobStep& s, const JobStep& slice, int frame,
                       const std::vector<SliceSample>& samples) const {
    const std::string& name = s.text("camera");
    if (name == "matrix") return matrix_camera(s);
    int w = static_cast<int>(s.integer("width")), h = static_cast<int>(s.integer("height"));
    if (const Camera* cc = (name == "orbit" || name == "path" || name == "auto") ? nullptr : capture_.camera(name)) {
      Camera c = *cc;
      if ((w > 0 && w != c.width) || (h > 0 && h != c.height)) {  // rescale the intrinsics
        const double sx = (w > 0 ? w : c.width) / static_cast<double>(c.width);
        const double sy = (h > 0 ? h : c.height) / static_cast<double>(c.height);
        // Pixel centres sit at integers, so pixel edges at -0.5: x' = (x + 0.5) s - 0.5.
        c.K.row(0) *= sx;
        c.K.row(1) *= sy;
        c.K(0, 2) += 0.5 * sx - 0.5;
        c.K(1, 2) += 0.5 * sy - 0.5;
        c.width = w > 0 ? w : c.width;
        c.height = h > 0 ? h : c.height;
      }
      return c;
    }
    w = w > 0 ? w : 640;
    h = h > 0 ? h : 480;
    const double fov = s.number("fov");
    if (name == "auto") {
      Bounds4 b;
      for (const SliceSample& x : samples) {
        const float p[4] = {x.position[0], x.position[1], x.position[2], 0};
        b.extend(p);
      }
      if (b.empty()) b.extend(std::array<float, 4>{0, 0, 0, 0}.data());
      // A line slice's 3D space is (along the line, into the view, time): look into it.
      return frame_bounds(b, w, h, fov, slice.text("kind") == "line" ? 1 : -1);
    }
    Camera intr = pinhole(w, h, fov, CameraKey{});
    if (name == "orbit") {
      const auto& c = s.vec("orbit_centre");
      const auto& deg = s.vec("orbit_degrees");
      return CameraPath::orbit(intr, Eigen::Vector3d(c[0], c[1], c[2]), s.number("orbit_radius"),
                               s.number("orbit_height"), deg[0], deg[1], first_, last_)
          .at(frame);
    }
    CameraPath path;
    path.intrinsics = intr;
    for (const JobKeyframe& k : s.at("keyframes").keys) {
      path.keys.push_back(look_at(k.frame, Eigen::Vector3d(k.position[0], k.position[1], k.position[2]),
                                  Eigen::Vector3d(k.look_at[0], k.look_at[1], k.look_at[2]), Eigen::Vector3d(0, 1, 0)));
    }
    return path.at(frame);
  }

  void process(Unit* u) const {
    const auto t0 = Clock::now();
    const JobStep& step = job_.steps[u->step];
    const Hyperslice slice = slice_for(job_.steps[u->slice], u->frame);
    std::vector<SliceSample> samples;
    SliceStats ss;
    u->status = read_slice(*store_, slice, mask_of(step), &samples, &ss);
    if (!u->status.is_ok()) return;
    u->samples = samples.size();
    u->tiles_read = ss.tiles_read;
    const std::string base = expand_frame_pattern(step.text("output"), u->frame);
    if ((u->status = ensure_parent(base)).is_ok() == false) return;
    if (step.op == "render.splat") {
      SplatOptions so;
      so.splat_scale = step.number("splat_scale");
      so.lowpass = step.number("lowpass");
      so.depth_tolerance = step.number("depth_tolerance");
      so.boundary_alpha = step.number("boundary_alpha");
      so.threads = 1;  // units run in parallel already; one thread each keeps them apart
      if (step.flag("view_dependent") && have_capture_ && job_.steps[u->slice].text("kind") == "time") {
        for (const CaptureCamera& cc : capture_.cameras) so.camera_centres.push_back(cc.camera.centre());
        so.view_sigma_deg = step.number("view_sigma");
      }
      Image img;
      SplatStats st;
      splat_render(samples, render_camera(step, job_.steps[u->slice], u->frame, samples), so, &img, &st);
      u->fragments = st.fragments;
      if (step.flag("exr")) {
        u->status = write_exr(img, base + ".exr");
        if (!u->status.is_ok()) return;
        u->outputs.push_back(base + ".exr");
      }
      if (step.flag("png")) {
        u->status = write_png(img, base + ".png");
        if (!u->status.is_ok()) return;
        u->outputs.push_back(base + ".png");
      }
    } else if (step.op == "export.points") {
      const std::string& fmt = step.text("format");
      if (fmt == "ply") u->status = write_ply(samples, base);
      else if (fmt == "drc") u->status = write_draco(samples, base, static_cast<int>(step.integer("draco_bits")));
      else u->status = write_vdb_points(samples, base);
      if (u->status.is_ok()) u->outputs.push_back(base);
    }
    u->seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  }

  // Upper bound of one unit's memory: the samples of the blocks its slice meets (a block
  // is one frame of one tile for ingested footage), the decoded tiles pinned while they
  // are read, and the image.
  size_t unit_bytes(const Unit& u) const {
    const Hyperslice slice = slice_for(job_.steps[u.slice], u.frame);
    uint64_t samples = 0, largest_tile = 0;
    for (const TileKey& k : slice_candidate_tiles(*store_, slice)) {
      const TileMeta* m = store_->tile_meta(k);
      if (!slice.intersects(m->bounds)) continue;
      largest_tile = std::max<uint64_t>(largest_tile, m->count);
      for (const BlockRef& b : m->blocks) {
        if (slice.intersects(b.bounds)) samples += b.count;
      }
    }
    const JobStep& step = job_.steps[u.step];
    size_t pixels = 0;
    if (step.op == "render.splat") {
      const Camera* c = capture_.camera(step.text("camera"));
      const int w = step.integer("width") > 0 ? static_cast<int>(step.integer("width")) : (c ? c->width : 640);
      const int h = step.integer("height") > 0 ? static_cast<int>(step.integer("height")) : (c ? c->height : 480);
      pixels = static_cast<size_t>(w) * h;
    }
    return samples * kBytesPerSliceSample + largest_tile * sizeof(Hypersurfel) + pixels * kBytesPerPixel;
  }

  Status execute() {
    HV_RETURN_IF_ERROR(check_slices());
    std::vector<Unit*> todo;
    for (Unit& u : units_) {
      if (done_.count(unit_key(u.step, u.frame))) {
        ++report_->units_skipped;
        step_report(u.step).skipped++;
      } else {
        todo.push_back(&u);
      }
    }
    size_t worst = 1;
    for (Unit* u : todo) worst = std::max(worst, unit_bytes(*u));
    const size_t budget = opt_.mem_bytes - cache_bytes_;
    if (!todo.empty() && worst > budget) {
      return Status::invalid_argument("--mem " + format_bytes(opt_.mem_bytes) + " leaves " + format_bytes(budget) +
                                      " for work, but one output needs up to " + format_bytes(worst) +
                                      "; raise --mem");
    }
    const int threads = opt_.threads > 0 ? opt_.threads : tbb::this_task_arena::max_concurrency();
    const size_t tokens = std::max<size_t>(1, std::min<size_t>(budget / worst, 2 * threads));
    report_->units_in_flight = static_cast<int>(tokens);
    std::atomic<bool> failed{false};
    Status first_error;
    size_t next = 0;
    int finished = 0;
    tbb::task_arena arena(threads);
    arena.execute([&] {
      tbb::parallel_pipeline(
          tokens,
          tbb::make_filter<void, Unit*>(tbb::filter_mode::serial_in_order,
                                        [&](tbb::flow_control& fc) -> Unit* {
                                          if (next >= todo.size() || failed.load()) {
                                            fc.stop();
                                            return nullptr;
                                          }
                                          return todo[next++];
                                        }) &
              tbb::make_filter<Unit*, Unit*>(tbb::filter_mode::parallel,
                                             [&](Unit* u) {
                                               if (failed.load()) return u;
                                               try {
                                                 process(u);
                                               } catch (const std::exception& e) {
                                                 u->status = Status::io_error(e.what());
                                               }
                                               return u;
                                             }) &
              tbb::make_filter<Unit*, void>(tbb::filter_mode::serial_in_order, [&](Unit* u) {
                if (failed.load()) return;
                Status s = u->status;
                if (s.is_ok()) s = journal_->append(unit_key(u->step, u->frame) + "\n");
                if (s.is_ok()) s = journal_->sync();
                if (!s.is_ok()) {
                  first_error = s.with_context("step " + std::to_string(u->step + 1) + " (" + job_.steps[u->step].op +
                                               ") frame " + std::to_string(u->frame));
                  failed.store(true);
                  return;
                }
                StepReport& sr = step_report(u->step);
                sr.samples += u->samples;
                sr.tiles_read += u->tiles_read;
                sr.fragments += u->fragments;
                sr.seconds += u->seconds;
                sr.outputs.insert(sr.outputs.end(), u->outputs.begin(), u->outputs.end());
                ++report_->units_done;
                ++finished;
                if (opt_.on_progress) opt_.on_progress(finished, static_cast<int>(todo.size()));
              }));
    });
    if (failed.load()) return first_error;
    return Status::ok();
  }

  StepReport& step_report(int step) {
    for (StepReport& s : report_->steps) {
      if (s.index == step) return s;
    }
    return report_->steps.front();
  }

  Status encode_videos() {
    for (const JobStep& s : job_.steps) {
      if (s.op != "render.splat" || !s.flag("video") || !s.flag("png") || opt_.shards > 1) continue;
      if (job_.steps[slice_of(s.index)].text("kind") != "time") continue;
      if (run_program({"ffmpeg", "-version"}, true) != 0) {
        std::fprintf(stderr, "hv run: %s: ffmpeg is not installed, no MP4 written (apt-get install ffmpeg)\n",
                     s.where("video").c_str());
        continue;
      }
      std::string pattern, stem;
      video_names(s.text("output"), &pattern, &stem);
      const std::string mp4 = stem + ".mp4";
      // No shell: every argument is passed as it is (a ' or $ in a path is just a character).
      const std::vector<std::string> argv = {
          "ffmpeg", "-y", "-loglevel", "error", "-framerate", std::to_string(fps_), "-start_number",
          std::to_string(first_), "-i", pattern + ".png", "-frames:v", std::to_string(last_ - first_ + 1), "-vf",
          "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-c:v", "libx264", "-pix_fmt", "yuv420p", "-f", "mp4", mp4 + ".tmp"};
      if (run_program(argv, false) != 0 || !publish_output(mp4 + ".tmp", mp4).is_ok()) {
        return Status::io_error(s.where("video") + ": ffmpeg failed to encode " + mp4);
      }
      step_report(s.index).outputs.push_back(mp4);
    }
    return Status::ok();
  }

  int slice_of(int step) const {  // the ops.slice step in force at `step`
    int slice = 0;
    for (const JobStep& s : job_.steps) {
      if (s.index >= step) break;
      if (s.op == "ops.slice") slice = s.index;
    }
    return slice;
  }

  const Job& job_;
  const RunOptions& opt_;
  RunReport* report_;
  std::unique_ptr<Store> store_;
  Capture capture_;
  bool have_capture_ = false;
  size_t cache_bytes_ = 0;
  int first_ = 0, last_ = 0;
  double fps_ = 25;
  std::vector<Unit> units_;
  std::set<std::string> done_;
  std::unique_ptr<WritableFile> journal_;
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
    j["steps"].push_back({{"step", s.index + 1}, {"op", s.op}, {"units", s.units}, {"skipped", s.skipped},
                          {"samples", s.samples}, {"tiles_read", s.tiles_read}, {"fragments", s.fragments},
                          {"seconds", s.seconds}, {"outputs", s.outputs.size()}});
    if (s.windows > 0) j["steps"].back()["windows"] = s.windows;
  }
  return j.dump(2);
}

Status run_job(const Job& job, const RunOptions& options, RunReport* report) {
  *report = RunReport{};
  if (options.shards < 1 || options.shard < 0 || options.shard >= options.shards) {
    return Status::invalid_argument("--shard must be i/N with 0 <= i < N");
  }
  Runner r(job, options, report);
  return r.run();
}

}  // namespace hv
