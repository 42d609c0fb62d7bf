#pragma once
// Screen-space input of selection steps, internal to jobs/: marquee and lasso corners,
// brush and stroke points in pixels of a capture camera. Brush points become spheres on
// the front surface of a z-buffer (render/pick.h).

#include <string>
#include <vector>

#include "jobs/job.h"
#include "jobs/src/operator.h"
#include "ops/ops.h"
#include "render/image.h"

namespace hv {

// Screen points (x, y[, frame]) of `option`, every `stride` numbers, must lie in `cam`'s image.
Status check_screen_points(const JobStep& step, const std::string& option, size_t stride,
                           const Camera& cam);

// The 3D paintbrush (Sect. 4.1): each screen point's sphere centre is the front surface
// under it in a render of its frame (step option "depth": nearest or median; "radius" in
// metres). `option` holds (x, y) pairs painted on `frame`, or (x, y, frame) triples when
// stride is 3.
Status brush_dabs(const Store& store, const JobStep& step, const std::string& option, size_t stride,
                  int frame, const Camera& cam, std::vector<BrushDab>* dabs);

// Table strokes ({camera or view, frame, points}, JobStroke) of a strokes option.
//
// "file:line:col: step N (op) object_strokes[i]", for messages about one table stroke.
std::string stroke_where(const JobStep& step, const std::string& option, size_t index);

// The camera a stroke is painted in: a capture camera, or the camera of render step
// `view` of the job at the stroke's frame (an orbit, a path, matrices; not "auto").
Camera stroke_camera(const JobStroke& stroke, const Capture* capture,
                     const std::vector<JobStep>& steps, int first, int last);
// That a stroke's camera exists (a capture camera, or `view`, a render step of the job
// that looks through a camera, at the stroke's frame) and its frame is the store's;
// InvalidArgument starting with `at` otherwise.
Status check_stroke_view(const JobStroke& stroke, const std::string& at, const CheckContext& ctx);
// check_inputs of a strokes option: each stroke's camera exists and its points lie in
// that camera's image; `corners` 4: each stroke is a marquee [x0, y0, x1, y1].
Status check_strokes(const JobStep& step, const std::string& option, size_t corners,
                     const CheckContext& ctx);

// The z-buffers strokes were painted on, by view (the camera itself, not its name) and
// frame: each rendered once, the most recently used kept within `max_bytes` (the last one
// always). The frame's samples alone make a z-buffer, so it holds for any store version
// that changed nothing but selections (a front end keeps it with its cut session).
class StrokeZBuffer {
 public:
  explicit StrokeZBuffer(size_t max_bytes = 0) : max_bytes_(max_bytes) {}
  // The z-buffer of `frame` seen by `cam`, rendered unless it is held.
  Status get(const Store& store, const Camera& cam, int frame, const Image** out);
  size_t bytes() const;

 private:
  struct Held {
    std::string key;
    Image z;
  };
  std::vector<Held> held_;  // most recently used last
  size_t max_bytes_;
};

// Every number of a camera, as text (a key: two cameras that see alike have the same).
std::string camera_key(const Camera& cam);

// A table stroke's sphere centres, numbered `stroke` (BrushDab::stroke): the 3D
// paintbrush along its polyline, a centre every half a sphere's projected radius, each on
// the front surface under it (as brush_dabs). Points over no surface are skipped, and a
// stroke over none adds no dab (the graph cut warns and goes on without it).
Status stroke_dabs(const Store& store, const JobStep& step, const std::string& option, size_t index,
                   const Camera& cam, int stroke, StrokeZBuffer* zbuffer,
                   std::vector<BrushDab>* dabs);

// Sphere centres given as x, y, z, frame, ...
std::vector<BrushDab> sphere_dabs(const std::vector<double>& v);

// A frame option's value, or `fallback` when it is -1.
inline int frame_or(int64_t v, int fallback) { return v >= 0 ? static_cast<int>(v) : fallback; }

}  // namespace hv
