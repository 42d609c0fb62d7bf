// hv serve's views of the store (jobs/serve/preview.h).
#include "jobs/serve/preview.h"

#include <tbb/task_arena.h>

#include <Eigen/Core>
#include <chrono>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "jobs/job.h"
#include "jobs/operators/edit_ops.h"
#include "jobs/operators/operators.h"
#include "jobs/operators/support/transform_options.h"
#include "jobs/src/rig_capture.h"
#include "ops/select.h"
#include "ops/slice_reader.h"
#include "render/image.h"
#include "store/env.h"

namespace hv {
namespace {

std::string numbers(const std::vector<double>& v) {
  std::string out = "[";
  for (size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + nlohmann::json(v[i]).dump();
  return out + "]";
}

// An 8-bit grey or colour picture as an opaque image for write_png.
Image picture(int w, int h) {
  Image img;
  img.resize(w, h);
  for (size_t i = 0; i < img.rgba.size(); i += 4) img.rgba[i + 3] = 1;
  return img;
}

float linear_of_srgb8(int c) {
  const double v = c / 255.0;
  return static_cast<float>(v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4));
}

}  // namespace

void label_colour(uint32_t label, uint8_t rgb[3]) {
  const uint32_t h = label * 2654435761u;  // Knuth's multiplicative hash: near labels far apart
  rgb[0] = static_cast<uint8_t>(64 + (h >> 24) % 192);
  rgb[1] = static_cast<uint8_t>(64 + (h >> 16) % 192);
  rgb[2] = static_cast<uint8_t>(64 + (h >> 8) % 192);
}

bool view_mode_named(const std::string& name, ViewMode* out) {
  if (name == "plain")
    *out = ViewMode::kPlain;
  else if (name == "selection")
    *out = ViewMode::kSelection;
  else if (name == "mask")
    *out = ViewMode::kMask;
  else if (name == "depth")
    *out = ViewMode::kDepth;
  else if (name == "ids")
    *out = ViewMode::kIds;
  else
    return false;
  return true;
}

std::string view_step_toml(const ViewSpec& v, const std::string& output) {
  std::string t =
      "[[step]]\nop = \"render.splat\"\noutput = " + nlohmann::json(output).dump() + "\n";
  if (v.camera.empty()) {
    t += "camera = \"matrix\"\nK = " + numbers(v.K) +
         "\nworld_to_camera = " + numbers(v.world_to_camera) + "\n";
  } else {
    t += "camera = " + nlohmann::json(v.camera).dump() + "\n";
  }
  if (v.width) t += "width = " + std::to_string(v.width) + "\n";
  if (v.height) t += "height = " + std::to_string(v.height) + "\n";
  return t + "exr = false\n";
}

Status Preview::open(const std::string& store_path, size_t cache_bytes, size_t slice_bytes,
                     std::unique_ptr<Preview>* out) {
  std::unique_ptr<Preview> p(new Preview());
  p->path_ = store_path;
  p->cache_bytes_ = cache_bytes;
  p->slice_bytes_ = slice_bytes;
  HV_RETURN_IF_ERROR(p->reopen());
  *out = std::move(p);
  return Status::ok();
}

Status Preview::reopen() {
  std::lock_guard<std::mutex> lock(mu_);
  std::unique_ptr<Store> s;
  HV_RETURN_IF_ERROR(Store::open(Env::posix(), path_, OpenMode::kReadOnly, cache_bytes_, &s));
  if (s->frames().empty()) return Status::invalid_argument(path_ + ": the store holds no frames");
  store_ = std::move(s);
  has_capture_ = capture_from_rig(*store_, path_, &capture_);
  bounds_ = store_->summary().bounds;
  slice_frame_ = -1;
  samples_.clear();
  samples_.shrink_to_fit();
  return Status::ok();
}

void Preview::read(
    const std::function<void(const Store&, const Capture*, const Bounds4&)>& fn) const {
  std::lock_guard<std::mutex> lock(mu_);
  fn(*store_, capture(), bounds_);
}

uint64_t Preview::version() const {
  std::lock_guard<std::mutex> lock(mu_);
  return store_->version();
}

Status Preview::load_slice(int frame, const JobStep& slice_step, const std::string& key) {
  if (frame == slice_frame_ && key == slice_key_ && slice_version_ == store_->version())
    return Status::ok();
  samples_.clear();
  slice_frame_ = -1;
  SliceStats st;
  const Hyperslice hs = find_operator_impl("ops.slice")
                            ->slice(slice_step, frame, store_->options().grid.fps, capture());
  // Refused before it is read when the blocks it meets could hold more than its share
  // (the bound the runner plans a unit's memory with).
  uint64_t largest_tile = 0;
  const size_t need =
      samples_in_blocks_met(*store_, hs, slice_candidate_tiles(*store_, hs), &largest_tile) *
      sizeof(SliceSample);
  if (need > slice_bytes_) {
    samples_.shrink_to_fit();
    return Status::invalid_argument(
        "the view's slice may hold " + std::to_string(need >> 20) +
        " MiB of samples, more than --mem leaves it (" + std::to_string(slice_bytes_ >> 20) +
        " MiB): give hv serve more --mem (a frame may take an eighth of it)");
  }
  HV_RETURN_IF_ERROR(read_slice(*store_, hs, 0, &samples_, &st));
  slice_frame_ = frame;
  slice_key_ = key;
  slice_version_ = store_->version();
  return Status::ok();
}

Status Preview::render_png(const ViewSpec& view, int frame, ViewMode mode,
                           const std::string& selection, std::string* png, double* seconds,
                           size_t draft_samples) {
  std::lock_guard<std::mutex> lock(mu_);
  if (!view.camera.empty() && !(capture() && capture()->camera(view.camera))) {
    return Status::invalid_argument(
        "no capture camera '" + view.camera + "'" +
        (capture() ? " (" + capture()->camera_names() + ")" : " (the store has no rig)"));
  }
  return render_steps("[[step]]\nop = \"ops.slice\"\n" + view_step_toml(view, "view"), frame, mode,
                      selection, png, seconds, draft_samples);
}

// Called with mu_ held: the frame's time slice as a view keeps it (the same key, so a view
// of the frame and an edit's preview or the handles' centre share one read).
Status Preview::load_time_slice(int frame) {
  static const char* kStep = "[[step]]\nop = \"ops.slice\"\n";
  Job job;
  HV_RETURN_IF_ERROR(
      parse_job_text("<preview>", std::string("[job]\nstore = \"x\"\n") + kStep, {}, &job));
  return load_slice(frame, job.steps[0], kStep);
}

Status Preview::selection_centre(const std::string& selection, int frame, double centre[3],
                                 uint64_t* samples) {
  std::lock_guard<std::mutex> lock(mu_);
  if (!store_->frames().count(frame)) {
    return Status::invalid_argument("frame " + std::to_string(frame) + " is not in the store");
  }
  uint32_t bit = 0;
  HV_RETURN_IF_ERROR(selection_mask(*store_, selection, &bit));
  HV_RETURN_IF_ERROR(load_time_slice(frame));
  double sum[3] = {0, 0, 0};
  uint64_t n = 0;
  for (const SliceSample& x : samples_) {
    if (!(x.selection & bit)) continue;
    for (int k = 0; k < 3; ++k) sum[k] += x.position[k];
    ++n;
  }
  if (n == 0) {
    return Status::invalid_argument("selection '" + selection + "' has no samples at frame " +
                                    std::to_string(frame));
  }
  for (int k = 0; k < 3; ++k) centre[k] = sum[k] / static_cast<double>(n);
  *samples = n;
  return Status::ok();
}

Status Preview::render_line_slice_png(const LineSliceSpec& line, int width, int height,
                                      ViewMode mode, const std::string& selection, std::string* png,
                                      double* seconds) {
  auto num = [](double v) { return nlohmann::json(v).dump(); };
  const std::string text =
      "[[step]]\nop = \"ops.slice\"\nkind = \"line\"\ncamera = " +
      nlohmann::json(line.camera).dump() + "\nfrom = [" + num(line.from[0]) + ", " +
      num(line.from[1]) + "]\nto = [" + num(line.to[0]) + ", " + num(line.to[1]) +
      "]\nthickness = " + num(line.thickness) + "\ntime_scale = " + num(line.time_scale) +
      "\n[[step]]\nop = \"render.splat\"\noutput = \"view\"\ncamera = \"auto\"\nwidth = " +
      std::to_string(width) + "\nheight = " + std::to_string(height) + "\nexr = false\n";
  std::lock_guard<std::mutex> lock(mu_);
  return render_steps(text, *store_->frames().begin(), mode, selection, png, seconds);
}

// Called with mu_ held.
// Checked against the store and its cameras as a job's steps are, in order (a camera's
// matrices, a line's end points, a cutout's or an edit's selection).
Status Preview::check_steps(const Job& job) const {
  CheckContext check;
  check.store = store_.get();
  check.capture = capture();
  check.first = *store_->frames().begin();
  check.last = *store_->frames().rbegin();
  check.steps = &job.steps;
  for (const auto& [name, info] : store_->selections()) check.selections.insert(name);
  for (const JobStep& st : job.steps) {
    HV_RETURN_IF_ERROR(find_operator_impl(st.op)->check_inputs(st, &check));
    if (find_operator_impl(st.op)->phase() == OperatorPhase::kSlice) check.slice = &st;
  }
  return Status::ok();
}

// The frames of `from` (this store, or the one a paste reads) whose samples `map` can
// bring to this store's `frame`: its time row applied to their bounds at each time (a map
// that mixes space into time gathers several frames). At most kPreviewSourceFrames of
// them are read: a map that gathers more has no preview.
Status Preview::source_frames(const Affine4& map, int frame, const Store& from,
                              const Bounds4& from_bounds, int* first, int* last) const {
  constexpr int kPreviewSourceFrames = 64;
  const double fps = store_->options().grid.fps, from_fps = from.options().grid.fps;
  const double a_t = map.A(3, 3);
  if (!(std::abs(a_t) > 1e-9)) {
    return Status::invalid_argument(
        "no preview of a map that sends every time to one instant: Apply shows it (and Undo "
        "takes it back)");
  }
  if (from.frames().empty())
    return Status::invalid_argument("no preview: the source holds no samples");
  // The spatial part of the mapped time over the source's bounds (zero without mixing).
  double smin = 0, smax = 0;
  if (map.A.block<1, 3>(3, 0).norm() > 0) {
    smin = std::numeric_limits<double>::infinity(), smax = -smin;
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d x((c & 1) ? from_bounds.hi[0] : from_bounds.lo[0],
                              (c & 2) ? from_bounds.hi[1] : from_bounds.lo[1],
                              (c & 4) ? from_bounds.hi[2] : from_bounds.lo[2]);
      const double v = map.A.block<1, 3>(3, 0).dot(x);
      smin = std::min(smin, v), smax = std::max(smax, v);
    }
  }
  // q_t = a_t t + s + b_t lands on `frame` within half its mapped frame time.
  const double half = std::abs(a_t) * 0.5 / fps, at = frame / fps;
  double t0 = (at - half - map.b[3] - smax) / a_t, t1 = (at + half - map.b[3] - smin) / a_t;
  if (t0 > t1) std::swap(t0, t1);
  // Source frames whose time lies in [t0, t1] (the window already holds the half-frame
  // the mapper rounds by; 1e-6 of a frame for the rounding of the division).
  *first = std::max(*from.frames().begin(), static_cast<int>(std::ceil(t0 * from_fps - 1e-6)));
  *last = std::min(*from.frames().rbegin(), static_cast<int>(std::floor(t1 * from_fps + 1e-6)));
  if (*last - *first + 1 > kPreviewSourceFrames) {
    return Status::invalid_argument(
        "no preview: the map gathers frames " + std::to_string(*first) + "-" +
        std::to_string(*last) + " into this one (a preview reads at most " +
        std::to_string(kPreviewSourceFrames) + "); Apply shows it (and Undo takes it back)");
  }
  return Status::ok();
}

Status Preview::render_edit_preview_png(const ViewSpec& view, int frame,
                                        const std::string& step_toml, std::string* png,
                                        double* seconds) {
  std::lock_guard<std::mutex> lock(mu_);
  Job job;
  HV_RETURN_IF_ERROR(parse_job_text(
      "<preview>", "[job]\nstore = " + nlohmann::json(path_).dump() + "\n" + step_toml, {}, &job));
  const JobStep& step = job.steps.at(0);
  const std::string& op = step.op;
  const bool paste = op == "edit.paste";
  if (op != "edit.delete" && op != "edit.cut" && op != "edit.transform" && op != "edit.clone" &&
      !paste) {
    return Status::invalid_argument(
        "a preview is of edit.delete, edit.cut, edit.transform, edit.clone or edit.paste, not " +
        op);
  }
  HV_RETURN_IF_ERROR(check_steps(job));
  uint32_t bit = 0;  // the selection the edit takes away or moves
  if (!paste) HV_RETURN_IF_ERROR(selection_mask(*store_, step.text("selection"), &bit));
  const double fps = store_->options().grid.fps;
  if (!store_->frames().count(frame)) {
    return Status::invalid_argument("frame " + std::to_string(frame) + " is not in the store");
  }
  // The frame's samples (kept), less the selection's where it goes away.
  HV_RETURN_IF_ERROR(load_time_slice(frame));
  const bool removes = op == "edit.delete" || op == "edit.cut" || op == "edit.transform";
  std::vector<SliceSample> shown;
  std::vector<Eigen::Matrix4d> more_objects;  // the objects Apply adds (below)
  shown.reserve(samples_.size());
  for (const SliceSample& x : samples_) {
    if (!removes || !(x.selection & bit)) shown.push_back(x);
  }
  if (op == "edit.transform" || op == "edit.clone" || paste) {
    // The samples the edit brings to this frame, mapped by the edit's own map and
    // animation (ops/edit.h, EditMapper), read from every frame that can land here: of
    // this store's selection, or of the store a paste reads (its clipboard, or `from`,
    // in its scene units).
    Affine4 map = transform_of(step, fps);
    std::function<Affine4(int64_t)> animate;
    HV_RETURN_IF_ERROR(animation_of(step, *store_, map, &animate));
    const Store* from = store_.get();
    Bounds4 from_bounds = bounds_;
    std::unique_ptr<Store> other;
    uint32_t mask = bit;
    if (paste) {
      const bool clip = !step.text("clipboard").empty();
      const std::string source =
          clip ? clipboard_path(path_, step.text("clipboard")) : step.text("from");
      if (clip && !Store::exists(Env::posix(), source)) {
        return Status::invalid_argument("no clipboard '" + step.text("clipboard") + "' in " +
                                        path_ + " (Copy or Cut makes one)");
      }
      HV_RETURN_IF_ERROR(
          Store::open(Env::posix(), source, OpenMode::kReadOnly, cache_bytes_ / 4, &other));
      mask = 0;
      if (!step.text("selection").empty())
        HV_RETURN_IF_ERROR(selection_mask(*other, step.text("selection"), &mask));
      Affine4 units;  // its scene units to this store's, then the map (as paste_samples)
      units.A.topLeftCorner<3, 3>() *=
          store_->options().units_per_metre / other->options().units_per_metre;
      map = map.after(units);
      from = other.get();
      from_bounds = other->summary().bounds;
    }
    int first = 0, last = 0;
    HV_RETURN_IF_ERROR(source_frames(map, frame, *from, from_bounds, &first, &last));
    const EditMapper mapper(map, animate, fps);
    // The objects Apply adds for the mapped samples (one per object and, when animated,
    // per frame), after the store's: the render weighs their views as it will then.
    const bool same_rig = !paste || cameras_to_json(from->rig()) == cameras_to_json(store_->rig());
    std::map<uint32_t, uint32_t> moved;  // a source object -> its object here (this frame)
    auto object_here = [&](uint32_t old) {
      auto [it, added] =
          moved.emplace(old, static_cast<uint32_t>(store_->objects().size() + more_objects.size()));
      if (added) {
        more_objects.push_back(moved_object_to_capture(*from, old, same_rig,
                                                       animate ? animate(frame).after(map) : map));
      }
      return it->second;
    };
    const Hyperslice here = Hyperslice::time_range(frame, frame, fps);
    const double from_fps = from->options().grid.fps;
    std::vector<Hypersurfel> samples;
    for (int f = first; f <= last; ++f) {
      if (!from->frames().count(f)) continue;
      samples.clear();
      SliceStats st;
      HV_RETURN_IF_ERROR(
          read_slice_surfels(*from, Hyperslice::time_range(f, f, from_fps), &samples, &st));
      for (Hypersurfel x : samples) {
        if (mask && !(x.selection & mask)) continue;
        if (paste) x.selection = 0;  // pasted samples join no selection of this store's
        HV_RETURN_IF_ERROR(mapper.map(x, [&](const Hypersurfel& o, int64_t g) {
          if (g == frame) {
            SliceSample p;
            here.project(o, 1.0 / fps, &p);
            p.object = object_here(x.object);
            shown.push_back(p);
          }
          return Status::ok();
        }));
      }
    }
  }
  return render_steps("[[step]]\nop = \"ops.slice\"\n" + view_step_toml(view, "view"), frame,
                      ViewMode::kPlain, "", png, seconds, 0, &shown, &more_objects);
}

Status Preview::render_steps(const std::string& steps, int frame, ViewMode mode,
                             const std::string& selection, std::string* png, double* seconds,
                             size_t draft_samples, const std::vector<SliceSample>* replace,
                             const std::vector<Eigen::Matrix4d>* more_objects) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!store_->frames().count(frame)) {
    return Status::invalid_argument("frame " + std::to_string(frame) + " is not in the store (" +
                                    std::to_string(*store_->frames().begin()) + ".." +
                                    std::to_string(*store_->frames().rbegin()) + ")");
  }
  uint32_t bit = 0;
  if (mode == ViewMode::kSelection || mode == ViewMode::kMask) {
    if (selection.empty()) return Status::invalid_argument("this view mode needs a selection");
    HV_RETURN_IF_ERROR(selection_mask(*store_, selection, &bit));
  }
  // The steps exactly as a job file gives them: the parser fills every default.
  Job job;
  HV_RETURN_IF_ERROR(parse_job_text(
      "<view>", "[job]\nstore = " + nlohmann::json(path_).dump() + "\n" + steps, {}, &job));
  HV_RETURN_IF_ERROR(check_steps(job));
  HV_RETURN_IF_ERROR(load_slice(frame, job.steps[0], steps.substr(0, steps.find("[[step]]", 1))));
  const std::vector<SliceSample>* samples = replace ? replace : &samples_;
  std::vector<SliceSample> changed;
  if (draft_samples > 0 &&
      samples->size() > draft_samples) {  // every k-th sample, sqrt(k) times wider
    const std::vector<SliceSample>& all = *samples;
    const size_t stride = (all.size() + draft_samples - 1) / draft_samples;
    changed.reserve(all.size() / stride + 1);
    for (size_t i = 0; i < all.size(); i += stride) changed.push_back(all[i]);
    job.steps[1].options.at("splat_scale").d *= std::sqrt(static_cast<double>(stride));
    samples = &changed;
  }
  if (mode == ViewMode::kSelection || mode == ViewMode::kMask) {
    if (samples != &changed) changed = *samples;
    for (SliceSample& s : changed) {
      const bool in = (s.selection & bit) != 0;
      if (mode == ViewMode::kMask) {
        s.label = in ? 1 : 2;
      } else if (in) {  // the overlay: half way to red
        s.colour[0] = static_cast<uint8_t>((s.colour[0] + 255) / 2);
        s.colour[1] = static_cast<uint8_t>(s.colour[1] / 2);
        s.colour[2] = static_cast<uint8_t>(s.colour[2] / 2);
      }
    }
    samples = &changed;
  }
  UnitContext ctx;
  ctx.store = store_.get();
  ctx.more_objects = more_objects;
  ctx.capture = capture();
  ctx.slice = &job.steps[0];
  ctx.per_frame_slice = find_operator_impl("ops.slice")->per_frame(job.steps[0]);
  ctx.first = *store_->frames().begin();
  ctx.last = *store_->frames().rbegin();
  ctx.frame = frame;
  ctx.threads = tbb::this_task_arena::max_concurrency();
  if (!scratch_) scratch_ = find_operator_impl("render.splat")->new_scratch();
  ctx.scratch = scratch_.get();
  Image img;
  Camera cam;
  HV_RETURN_IF_ERROR(render_splat_image(job.steps[1], ctx, *samples, &img, &cam));
  if (mode == ViewMode::kMask || mode == ViewMode::kDepth || mode == ViewMode::kIds) {
    Image out = picture(img.width, img.height);
    float znear = INFINITY, zfar = 0;
    for (float z : img.z) {
      if (z > 0) znear = std::min(znear, z), zfar = std::max(zfar, z);
    }
    for (size_t i = 0; i < img.id.size(); ++i) {
      float* p = &out.rgba[4 * i];
      if (mode == ViewMode::kMask) {
        p[0] = p[1] = p[2] = img.id[i] == 1 && img.rgba[4 * i + 3] >= 0.5f ? 1.f : 0.f;
      } else if (mode == ViewMode::kDepth) {
        const float z = img.z[i];
        const float g = z > 0 ? 1.f - 0.85f * (z - znear) / std::max(1e-6f, zfar - znear) : 0.f;
        p[0] = p[1] = p[2] = linear_of_srgb8(static_cast<int>(std::lround(255 * g)));
      } else if (img.id[i] != 0 && img.rgba[4 * i + 3] >= 0.5f) {
        uint8_t c[3];
        label_colour(img.id[i], c);
        for (int k = 0; k < 3; ++k) p[k] = linear_of_srgb8(c[k]);
      }
    }
    img = std::move(out);
  }
  std::unique_ptr<Env> mem = new_mem_env();
  FrameCompression files;
  HV_RETURN_IF_ERROR(write_png(img, "/view.png", mem.get(), nullptr, files.png));
  HV_RETURN_IF_ERROR(mem->read_file("/view.png", png));
  if (seconds)
    *seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return Status::ok();
}

}  // namespace hv
