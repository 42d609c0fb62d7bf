#pragma once
// Decoded images of one camera at one frame, and the reader that validates them.
// Depth is converted to scene units on load; 0 marks "no depth" (hole).
// Plain values; load_camera_frame() is thread-safe (no shared state).

#include <cstdint>
#include <string>
#include <vector>

#include "ingest/capture.h"
#include "store/base/status.h"

namespace hv {

struct FrameImages {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;   // row-major from the top row, 3 bytes per pixel
  std::vector<float> depth;   // scene units, camera z or world z per the encoding; 0 = none
  std::vector<uint32_t> ids;  // empty when the camera has no ids pattern
  // For a camera with a colour balance whose file holds more than 8 bits (16-bit, half or
  // float, linear light, an OpenColorIO space): its colour in linear light before
  // quantisation, 3 floats a pixel, so the balance quantises once (apply_colour_balance
  // frees it); else empty.
  std::vector<float> linear;
  size_t bytes() const {
    return rgb.size() + depth.size() * 4 + ids.size() * 4 + linear.size() * 4;
  }
};

// Reads and checks colour, depth (and ids) of camera `cam` at `frame`. Every error names
// the file: missing, unreadable or truncated, wrong size, wrong bit depth, NaN, infinite
// or negative depth.
Status load_camera_frame(const Capture& capture, int cam, int frame, FrameImages* out);

// Cheap header-only check that every file of every frame exists and has the right size
// and bit depth, so bad input is reported before any ingest work starts.
Status check_capture_files(const Capture& capture, int first_frame, int last_frame);

}  // namespace hv
