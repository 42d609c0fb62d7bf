#pragma once
// Screen-space input of selection steps, internal to jobs/: marquee and lasso corners,
// brush and stroke points in pixels of a capture camera. Brush points become spheres on
// the front surface of a z-buffer (render/pick.h).

#include <string>
#include <vector>

#include "jobs/job.h"
#include "ops/ops.h"

namespace hv {

// Screen points (x, y[, frame]) of `option`, every `stride` numbers, must lie in `cam`'s image.
Status check_screen_points(const JobStep& step, const std::string& option, size_t stride, const Camera& cam);

// The 3D paintbrush (Sect. 4.1): each screen point's sphere centre is the front surface
// under it in a render of its frame (step option "depth": nearest or median; "radius" in
// metres). `option` holds (x, y) pairs painted on `frame`, or (x, y, frame) triples when
// stride is 3.
Status brush_dabs(const Store& store, const JobStep& step, const std::string& option, size_t stride, int frame,
                  const Camera& cam, std::vector<BrushDab>* dabs);

// Sphere centres given as x, y, z, frame, ...
std::vector<BrushDab> sphere_dabs(const std::vector<double>& v);

// A frame option's value, or `fallback` when it is -1.
inline int frame_or(int64_t v, int fallback) { return v >= 0 ? static_cast<int>(v) : fallback; }

}  // namespace hv
