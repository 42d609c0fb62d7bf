#pragma once
// Reading a matte painted in a capture camera (ops.select tool = "mask": a roto mask from
// Nuke, one image per frame), for ops/select.h's MaskRegion.
#include <cstdint>
#include <string>
#include <vector>

#include "store/base/status.h"
#include "store/model/camera.h"

namespace hv {

// The masks of frames [first, last] of `pattern` ({frame} / {frame:04} ...), each
// width x height bits of `camera` (pixel i is bit i % 64 of word i / 64), set where the
// matte reaches `threshold`: the alpha of an
// image with one (2 or 4 channels), else its first channel, as 0..1. Rows are the image's
// as shown (row 0 on top), as the camera's pixels are. NotFound naming a missing file,
// InvalidArgument naming one of another size.
Status load_masks(const std::string& pattern, int first, int last, const Camera& camera,
                  double threshold, std::vector<std::vector<uint64_t>>* out);
// The same checks on the headers only (before anything runs).
Status check_masks(const std::string& pattern, int first, int last, const Camera& camera);

}  // namespace hv
