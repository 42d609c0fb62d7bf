#pragma once
// Per-camera colour balance: a gain and an offset per camera and channel, in linear light,
// that make the cameras agree where they see the same surface, so neighbouring cameras'
// exposure differences do not show as brightness seams where their samples meet
// (issue 11; docs/ingest.md, "Colour balance").
//
// estimate_colour_balance() pairs samples of different cameras on the same surface (the
// nearest sample of the other camera within `radius_m`, normals within `max_normal_deg`,
// neither at a silhouette) over a few frames and solves, per channel, the gains from the
// median log ratio of each pair of cameras' paired colours and then the offsets from the
// median difference, by least squares over the pairs of cameras, with the geometric mean
// gain 1 and the mean offset 0 (or the reference camera's fixed at 1 and 0). The
// result is stored in the capture manifest (`colour_gain`, `colour_offset` per camera),
// and ingest applies it to every colour pixel as it is read: removing the keys switches
// it off. Thread-safety: plain functions.
#include <array>
#include <string>
#include <vector>

#include "ingest/capture.h"
#include "ingest/frame_images.h"

namespace hv {

struct ColourBalanceOptions {
  std::vector<int> frames;     // empty: the capture's first, middle and last frame
  double radius_m = 0.01;      // pairing distance, metres
  double max_normal_deg = 30;  // pairing: normals at most this far apart
  int stride = 2;              // pair every stride-th sample in u and v (speed)
  std::string reference;       // a camera name fixed at gain 1, offset 0; "": the mean
};

struct CameraBalance {
  std::string camera;
  std::array<double, 3> gain{1, 1, 1};
  std::array<double, 3> offset{0, 0, 0};  // linear light, 0..1
  uint64_t pairs = 0;                     // pairs this camera took part in
};

struct ColourBalanceReport {
  std::vector<CameraBalance> cameras;  // in capture order
  uint64_t pairs = 0;
  double rms_before = 0;  // RMS difference of paired samples, 8-bit sRGB levels, as captured
  double rms_after = 0;   // the same with the balance applied
  double seconds = 0;
  std::string to_json() const;
};

// The balance that would make the capture's cameras agree, as ingest would read them
// (with the colour_gain and colour_offset they already have: clear those first to
// estimate from the footage as captured). Errors name the capture, the frame or the
// camera (no overlap at all is one).
Status estimate_colour_balance(const Capture& capture, const ColourBalanceOptions& options,
                               ColourBalanceReport* report);

// The report's gains and offsets written into the capture's cameras.
void set_colour_balance(const ColourBalanceReport& report, Capture* capture);

// The camera's colour balance applied to a decoded frame; does nothing (bit for bit)
// when the camera has none.
void apply_colour_balance(const CaptureCamera& camera, FrameImages* images);

}  // namespace hv
