#pragma once
// The camera a render step looks through, internal to jobs/: a capture camera (its
// intrinsics rescaled to the step's width and height), an orbit, a keyframed path or
// given matrices. render.splat renders through it; selection steps map strokes painted
// on its images back into the scene.

#include <string>

#include "ingest/capture.h"
#include "jobs/job.h"
#include "store/model/camera.h"

namespace hv {

// A render step's image size where neither the step nor a capture camera gives one.
constexpr int kDefaultViewWidth = 640, kDefaultViewHeight = 480;

// The step's width and height, each `fallback_*` where the step gives none (0).
void view_size(const JobStep& step, int fallback_width, int fallback_height, int* width,
               int* height);

// Whether a render step's camera is known before its slice is read: every camera but
// "auto" (which frames the slice's bounds). Other steps ask the step's operator
// (Operator::view), which render.splat answers with these two.
bool view_camera_is_fixed(const JobStep& step);

// `step`'s camera at output `frame` of a job over frames [first, last] (orbits and paths
// move with the frame). The step must have render.splat's camera options, and a capture
// camera name must be one `capture` holds (the job checks both first).
Camera view_camera(const JobStep& step, const Capture* capture, int first, int last, int frame);

}  // namespace hv
