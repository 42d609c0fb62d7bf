#pragma once
// hv synth: deterministic synthetic capture of a procedural room (floor, walls, a table,
// a ball) with a walking, textured figure (or of a second scene, the lounge, below) whose limbs
// swing non-rigidly, seen by N calibrated cameras on an arc. Ray-cast into depth EXR (metres,
// camera z), colour PNG and a ground-truth object-id PNG per camera and frame, plus capture.toml.
// The palette is shared between figure and room, so colour alone does not separate them.
// Output depends only on the options (any thread count gives identical files).

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "ingest/capture.h"
#include "store/base/status.h"

namespace hv {

// Object ids written to the id images (0 = nothing hit).
enum SynthObject : uint32_t {
  kSynthNone = 0,
  kSynthFloor = 1,
  kSynthWalls = 2,
  kSynthTable = 3,
  kSynthBall = 4,
  kSynthFigure = 5,
  kSynthSofa = 6,  // the lounge's
  kSynthPlant = 7,
  kSynthRoller = 8,  // the lounge's rolling ball
};

// "floor", "walls", ... for an id above; "id N" for any other.
std::string synth_object_name(uint32_t id);

// The room: floor, blue-grey walls, a table, a ball and the walking figure. The lounge:
// other floor and wall colours, a sofa, a potted plant and a ball rolling across the
// floor, and no figure (tests and the demo paste the room's figure into it).
enum class SynthScene { kRoom, kLounge };

struct SynthOptions {
  uint64_t seed = 1;
  SynthScene scene = SynthScene::kRoom;
  int cameras = 4;
  int width = 320;
  int height = 240;
  int frames = 24;
  double fps = 25.0;
  double arc_deg = 100.0;        // cameras spread over this arc, facing the room
  double depth_noise = 0.0005;   // sigma of depth noise in metres at 1 m (grows with z^2)
  double colour_noise = 2.0;     // sigma of colour noise, 8-bit levels
  double hole_fraction = 0.002;  // share of pixels with no depth
  // Depth as real footage gives it. depth_8bit_near/far (metres, both > 0): 8-bit inverse
  // depth between those planes, MSR's encoding (msr-inverse8, camera z): about 2.6 cm
  // steps at 3.5 m for 1.5 to 8 m; a hole is written as the far plane, since 8-bit depth has
  // no "none". flying_pixels: the share of the pixels on a depth edge (a 4-neighbour more
  // than 10 % farther) whose depth is a mix of the two surfaces, as time-of-flight and
  // stereo sensors make, keeping the pixel's own colour.
  double depth_8bit_near = 0, depth_8bit_far = 0;
  double flying_pixels = 0;
  // Camera i of n records linear light times 1 + exposure_spread (2 i / (n - 1) - 1):
  // neighbouring cameras' exposures differ, as real rigs' do (colour balance tests).
  double exposure_spread = 0;
  // Colour integrated over each pixel on a supersample x supersample grid of rays (a
  // sensor's box filter: edges anti-aliased, mixed pixels at silhouettes, as real footage
  // has them); 1: the pixel centre's ray alone. Depth and ids are always the centre ray's.
  int supersample = 1;
  // Ground-truth views that are not part of the capture, each at every frame, written to
  // OUT/truth/NAME/ (colour, float depth, ids; no noise, no holes, exposure 1) with their
  // manifest OUT/truth/views.toml (the capture format): "midway" (midN(N+1), halfway along
  // the arc between neighbouring cameras), "above" (over the rig's middle, 1.6 m higher),
  // "dolly" (the rig's middle moved 40 % of the way to the room's centre).
  std::vector<std::string> truth_views;
  int threads = 0;  // 0: all cores
  // Called after each image set (one camera, one frame) is written, from one thread at a
  // time: images done and in all.
  std::function<void(int done, int total)> on_progress;
};

// Writes the capture into out_dir (created if needed) and returns its manifest.
Status synthesise(const SynthOptions& options, const std::string& out_dir, Capture* capture);

// Ray-casts the scene at `time` seconds: returns the object id hit (0 if none), and fills
// distance along the unit ray, unit normal and linear albedo. Exposed for tests.
uint32_t synth_trace(double time, const double origin[3], const double dir[3], double* dist,
                     double normal[3], double albedo[3], SynthScene scene = SynthScene::kRoom);

}  // namespace hv
