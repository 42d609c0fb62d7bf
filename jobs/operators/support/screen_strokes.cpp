// Screen-space input of selection steps (jobs/operators/support/screen_strokes.h).
#include "jobs/operators/support/screen_strokes.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

#include "jobs/operators/operators.h"
#include "render/render.h"

namespace hv {

Status check_screen_points(const JobStep& step, const std::string& option, size_t stride,
                           const Camera& cam) {
  const auto& pts = step.vec(option);
  for (size_t i = 0; i + 1 < pts.size(); i += stride) {
    if (pts[i] < 0 || pts[i] > cam.width - 1 || pts[i + 1] < 0 || pts[i + 1] > cam.height - 1) {
      return Status::invalid_argument(step.where(option) + ": point (" + std::to_string(pts[i]) +
                                      ", " + std::to_string(pts[i + 1]) + ") is outside " +
                                      cam.name + "'s " + std::to_string(cam.width) + "x" +
                                      std::to_string(cam.height) + " image");
    }
  }
  return Status::ok();
}

namespace {

size_t image_bytes(const Image& z) {
  return z.rgba.capacity() * sizeof(float) + z.z.capacity() * sizeof(float) +
         z.id.capacity() * sizeof(uint32_t);
}

}  // namespace

std::string camera_key(const Camera& c) {
  std::ostringstream k;
  k.precision(17);
  k << c.width << 'x' << c.height << ' ' << c.K.reshaped().transpose() << ' ' << c.k1 << ' ' << c.k2
    << ' ' << c.R.reshaped().transpose() << ' ' << c.t.transpose() << ' ' << c.bottom_left_origin;
  return k.str();
}

Status StrokeZBuffer::get(const Store& store, const Camera& cam, int frame, const Image** out) {
  const std::string key = camera_key(cam) + " @ " + std::to_string(frame);
  for (size_t i = 0; i < held_.size(); ++i) {
    if (held_[i].key != key) continue;
    std::rotate(held_.begin() + i, held_.begin() + i + 1, held_.end());  // now the most recent
    *out = &held_.back().z;
    return Status::ok();
  }
  std::vector<SliceSample> samples;
  HV_RETURN_IF_ERROR(read_slice(
      store, Hyperslice::time_range(frame, frame, store.options().grid.fps), 0, &samples, nullptr));
  Held h{key, Image{}};
  splat_render(samples, cam, SplatOptions{}, &h.z, nullptr);
  std::vector<uint32_t>().swap(h.z.id);  // picking reads depth and alpha alone
  held_.push_back(std::move(h));
  while (held_.size() > 1 && bytes() > max_bytes_) held_.erase(held_.begin());
  *out = &held_.back().z;
  return Status::ok();
}

size_t StrokeZBuffer::bytes() const {
  size_t b = 0;
  for (const Held& h : held_) b += image_bytes(h.z);
  return b;
}

std::string stroke_where(const JobStep& s, const std::string& option, size_t index) {
  return s.at(option).strokes[index].loc.to_string() + ": step " + std::to_string(s.index + 1) +
         " (" + s.op + ") " + option + "[" + std::to_string(index) + "]";
}

Camera stroke_camera(const JobStroke& k, const Capture* capture, const std::vector<JobStep>& steps,
                     int first, int last) {
  if (k.view == 0) return *capture->camera(k.camera);
  const JobStep& v = steps[k.view - 1];
  Camera c;
  find_operator_impl(v.op)->view(v, capture, first, last, static_cast<int>(k.frame),
                                 &c);  // check_strokes checked it
  return c;
}

Status check_stroke_view(const JobStroke& k, const std::string& at, const CheckContext& ctx) {
  if (k.view > 0) {
    const size_t v = static_cast<size_t>(k.view);
    const JobStep* r = ctx.steps && v <= ctx.steps->size() ? &(*ctx.steps)[v - 1] : nullptr;
    const Operator* op = r ? find_operator_impl(r->op) : nullptr;
    if (!op || !op->has_view(*r)) {
      return Status::invalid_argument(
          at + ": view = " + std::to_string(v) +
          " must be the number of a render step "
          "of this job whose camera is a capture camera, orbit, path or matrix");
    }
    Camera c;
    if (!op->view(*r, ctx.capture, ctx.first, ctx.last, static_cast<int>(k.frame), &c)) {
      return Status::invalid_argument(at + ": view = " + std::to_string(v) +
                                      " renders through camera '" + r->text("camera") +
                                      "', which the capture does not hold");
    }
  } else if (k.view < 0) {
    return Status::invalid_argument(
        at + ": view must be 0 (none) or the number of a render step of this job");
  } else if (!ctx.capture || !ctx.capture->camera(k.camera)) {
    return Status::invalid_argument(
        at + ": no capture camera '" + k.camera + "'" +
        (ctx.capture ? " (cameras: " + ctx.capture->camera_names() + ")"
                     : " (the job needs job.capture or a store that records its rig)"));
  }
  if (ctx.store && !ctx.store->frames().count(static_cast<int32_t>(k.frame))) {
    return Status::invalid_argument(at + ": frame " + std::to_string(k.frame) +
                                    " is not in the store");
  }
  return Status::ok();
}

Status check_strokes(const JobStep& s, const std::string& option, size_t corners,
                     const CheckContext& ctx) {
  const auto& strokes = s.at(option).strokes;
  for (size_t i = 0; i < strokes.size(); ++i) {
    const JobStroke& k = strokes[i];
    const std::string at = stroke_where(s, option, i);
    if (corners &&
        (k.points.size() != corners || !(k.points[2] > k.points[0] && k.points[3] > k.points[1]))) {
      return Status::invalid_argument(
          at + ": a marquee is points = [x0, y0, x1, y1] with x1 > x0, y1 > y0");
    }
    HV_RETURN_IF_ERROR(check_stroke_view(k, at, ctx));
    const Camera cam = stroke_camera(k, ctx.capture, *ctx.steps, ctx.first, ctx.last);
    for (size_t p = 0; p + 1 < k.points.size(); p += 2) {
      if (k.points[p] < 0 || k.points[p] > cam.width - 1 || k.points[p + 1] < 0 ||
          k.points[p + 1] > cam.height - 1) {
        return Status::invalid_argument(at + ": point (" + std::to_string(k.points[p]) + ", " +
                                        std::to_string(k.points[p + 1]) +
                                        ") is outside the view's " + std::to_string(cam.width) +
                                        "x" + std::to_string(cam.height) + " image");
      }
    }
  }
  return Status::ok();
}

Status stroke_dabs(const Store& store, const JobStep& s, const std::string& option, size_t index,
                   const Camera& cam, int stroke, StrokeZBuffer* zb, std::vector<BrushDab>* dabs) {
  const JobStroke& k = s.at(option).strokes[index];
  const double radius = s.number("radius") * store.options().units_per_metre;
  const PickDepth mode = s.text("depth") == "median" ? PickDepth::kMedian : PickDepth::kNearest;
  const int frame = static_cast<int>(k.frame);
  const Image* z = nullptr;
  HV_RETURN_IF_ERROR(zb->get(store, cam, frame, &z));
  double step = 1.0;  // pixels to the next centre: half the last sphere's projected radius
  auto dab = [&](double x, double y) {
    const int u = static_cast<int>(std::lround(x)), row = static_cast<int>(std::lround(y));
    float depth = 0;
    if (!pick_depth(*z, cam, u, row, radius, mode, &depth)) return;
    dabs->push_back(BrushDab{pick_point(cam, u, row, depth), frame, stroke});
    step = std::max(1.0, 0.5 * cam.K(0, 0) * radius / depth);
  };
  const auto& p = k.points;
  dab(p[0], p[1]);
  for (size_t i = 2; i + 1 < p.size(); i += 2) {
    const double dx = p[i] - p[i - 2], dy = p[i + 1] - p[i - 1], len = std::hypot(dx, dy);
    for (double a = step; a < len; a += step) dab(p[i - 2] + dx * a / len, p[i - 1] + dy * a / len);
    dab(p[i], p[i + 1]);
  }
  return Status::ok();  // a stroke over no surface adds no dab: the caller warns and skips it
}

Status brush_dabs(const Store& store, const JobStep& s, const std::string& option, size_t stride,
                  int frame, const Camera& cam, std::vector<BrushDab>* dabs) {
  const double fps = store.options().grid.fps;
  const double radius = s.number("radius") * store.options().units_per_metre;
  const PickDepth mode = s.text("depth") == "median" ? PickDepth::kMedian : PickDepth::kNearest;
  const auto& pts = s.vec(option);
  const std::set<int32_t>& frames = store.frames();
  int rendered = -1;
  Image z;
  for (size_t i = 0; i + 1 < pts.size(); i += stride) {
    const int f = stride == 3 ? static_cast<int>(std::lround(pts[i + 2])) : frame;
    if (f != rendered) {
      if (!frames.count(f)) {
        return Status::invalid_argument(s.where(stride == 3 ? option : "frame") + ": frame " +
                                        std::to_string(f) + " is not in the store");
      }
      std::vector<SliceSample> samples;
      HV_RETURN_IF_ERROR(
          read_slice(store, Hyperslice::time_range(f, f, fps), 0, &samples, nullptr));
      z = Image{};
      splat_render(samples, cam, SplatOptions{}, &z, nullptr);
      rendered = f;
    }
    const int u = static_cast<int>(std::lround(pts[i])),
              row = static_cast<int>(std::lround(pts[i + 1]));
    float depth = 0;
    if (!pick_depth(z, cam, u, row, radius, mode, &depth)) {
      return Status::invalid_argument(s.where(option) + ": point (" + std::to_string(u) + ", " +
                                      std::to_string(row) + ") hits no surface in " + cam.name +
                                      " at frame " + std::to_string(f));
    }
    dabs->push_back(BrushDab{pick_point(cam, u, row, depth), f});
  }
  return Status::ok();
}

std::vector<BrushDab> sphere_dabs(const std::vector<double>& v) {
  std::vector<BrushDab> d;
  for (size_t i = 0; i + 3 < v.size(); i += 4) {
    d.push_back(BrushDab{Eigen::Vector3d(v[i], v[i + 1], v[i + 2]),
                         static_cast<int>(std::lround(v[i + 3]))});
  }
  return d;
}

}  // namespace hv
