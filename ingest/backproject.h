#pragma once
// Back-projection of one camera's depth + colour frame into hypersurfels (paper Sect. 2,
// Eq. 1-2). Pure function of its inputs; thread-safe.
//
// Pixel rule (docs/ingest.md): a neighbour is "continuous" if it has depth and
// |d(neighbour) - d| <= discontinuity * d. d_u is the central difference when both u
// neighbours are continuous, else the one-sided difference to the continuous one;
// likewise d_v (with slope_window > 1, the least-squares slope over that many pixels each
// side, reached through continuous steps). A pixel with no continuous
// neighbour along u or along v lies on a sliver or a depth edge and is rejected. A pixel
// whose surface is seen at more than max_grazing_deg from its viewing ray keeps its
// footprint on its pixel with its depth slopes scaled down until the surface turns to
// that angle (kClamp, the default: an anisotropy-limited footprint, so a wall every
// camera sees steeply is still closed; docs/ingest.md says what it gains and costs), or
// is rejected (kDrop).
// A kept pixel with a farther surface, or a hole wider than one pixel, among its four
// neighbours (inside the image) lies on the near side of a silhouette and is flagged
// kFlagBoundary: boundary matting renders those samples semi-transparent.

#include <cstdint>
#include <string>
#include <vector>

#include "ingest/frame_images.h"
#include "store/model/camera.h"
#include "store/model/hypersurfel.h"

namespace hv {

struct BackprojectOptions {
  double discontinuity = 0.05;    // relative depth jump that separates two surfaces
  double max_grazing_deg = 80.0;  // steeper surfaces are clamped to it, or rejected
  enum class Grazing { kDrop, kClamp } grazing = Grazing::kClamp;
  // Pixels on each side the depth slopes (so tangents and normals) are fitted over: 1 is
  // the central difference; 0 chooses by depth encoding (default_slope_window).
  int slope_window = 0;
};

// BackprojectOptions::Grazing by name ("drop", "clamp"), as `hv ingest --grazing` takes it.
const char* grazing_name(BackprojectOptions::Grazing g);
bool parse_grazing(const std::string& name, BackprojectOptions::Grazing* out);

// The slope window for a depth encoding: 6 for 8-bit inverse depth (MSR), whose levels
// are flat terraces several pixels wide on a sloping surface; 1 otherwise.
int default_slope_window(bool eight_bit_depth);

struct BackprojectStats {
  uint64_t pixels = 0;
  uint64_t holes = 0;                   // no depth
  uint64_t rejected_discontinuity = 0;  // no continuous neighbour in u or v
  uint64_t rejected_grazing = 0;        // kDrop, or no normal at all
  uint64_t clamped_grazing = 0;         // kClamp: kept, turned to max_grazing_deg
  uint64_t boundary = 0;                // kept, flagged kFlagBoundary
  uint64_t surfels = 0;                 // kept
  void add(const BackprojectStats& o);
};

// Appends the hypersurfels of one view to *out, in row-major pixel order. Each sample's
// id is provenance_id(0, camera_index, pixel): the caller adds its frame.
// world_z: the depth map holds world z (MSR) instead of the camera's own z.
void backproject_view(const Camera& camera, uint16_t camera_index, const FrameImages& images,
                      bool world_z, float time, const BackprojectOptions& options,
                      std::vector<Hypersurfel>* out, BackprojectStats* stats);

}  // namespace hv
