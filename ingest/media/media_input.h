#pragma once
// Reading the media a compositing step places in the scene (jobs/operators/
// composite_quad_op.cpp): any image OpenImageIO reads, as 8-bit sRGB.
#include <string>

#include "store/base/status.h"
#include "store/model/media.h"

namespace hv {

// Float images (EXR, HDR) are taken as linear light and encoded to sRGB; integer images
// as sRGB already (16-bit scaled to 8). Grey is replicated, alpha dropped. NotFound or
// InvalidArgument naming the file.
Status load_rgb_image(const std::string& path, RgbImage* out);
// The same checks on the header only (a step's check before anything runs).
Status check_rgb_image(const std::string& path);

}  // namespace hv
