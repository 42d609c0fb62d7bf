#pragma once
// Media as point samples (paper Sect. 5, "Compositing"): a 2D image, or the frames of a
// 2D video, placed in the scene on a textured quad and sampled into hypersurfels of a new
// object, so it is depth-tested, matted, selected and transformed like captured content.
//
// The quad is a parallelogram: `corner` is the image's top-left corner, `right` runs
// along its top row and `down` along its left column (scene units). It is sampled on a
// regular grid of about `spacing` metres; each sample's tangents t1 = right / nu and
// t2 = down / nv span its cell (the Eq. 3 footprint), so the splats tile the quad without
// holes at any output resolution, and its colour is the image averaged over that cell in
// linear light (bilinear where a cell is smaller than a pixel). The normal faces the side
// the image reads correctly from (right x down points away from it).
// Thread-safety: needs the store's single writer.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "ops/edit.h"
#include "store/model/media.h"

namespace hv {

struct MediaQuad {
  Eigen::Vector3d corner = Eigen::Vector3d::Zero();  // the image's top-left corner
  Eigen::Vector3d right = Eigen::Vector3d::UnitX();  // top-left -> top-right
  Eigen::Vector3d down = -Eigen::Vector3d::UnitY();  // top-left -> bottom-left

  // The quad centred at `centre`, `width` by `height` scene units, facing along `normal`
  // (towards the viewer) with `up` projected onto its plane as the image's up. Fails
  // (naming nothing; the caller names the options) for a zero or parallel normal and up
  // or a size that is not positive.
  static bool from_centre(const Eigen::Vector3d& centre, const Eigen::Vector3d& normal,
                          const Eigen::Vector3d& up, double width, double height, MediaQuad* out);
  // The quad through four corners: top-left, top-right, bottom-right, bottom-left. False
  // when they are not a parallelogram (to 1 % of its size) or it has no area.
  static bool from_corners(const Eigen::Vector3d corners[4], MediaQuad* out);
};

// Default labels of media samples: 2^23 + object id, above any capture's labels and still
// exact in the EXR's float id channel (floats hold integers exactly up to 2^24).
constexpr uint32_t kMediaLabelBase = 1u << 23;

struct MediaQuadOptions {
  double spacing_m = 0.01;  // about this far apart where options.map puts them (metres; scene units
                            // via units_per_metre)
  int first_frame = 0, last_frame = 0;  // store frames the quad is shown on
  uint32_t label = 0;  // the samples' label (the EXR id channel); 0: kMediaLabelBase + object id
  size_t max_samples_per_frame = size_t{1} << 24;
};

struct MediaQuadStats {
  int nu = 0, nv = 0;    // samples along right and down
  uint32_t object = 0;   // the object the samples form
  uint64_t samples = 0;  // written, all frames
};

// Inserts the quad on every frame of [first_frame, last_frame]: frame_image(f) gives the
// image shown at store frame f (a still: the same one every time; a video: its frame).
// Samples get new ids, object `stats->object`, and options.select_as; options.map and
// options.animate move the quad as they move edited samples. One store transaction.
Status insert_media_quad(
    Store* dest, const MediaQuad& quad, const MediaQuadOptions& media,
    const std::function<Status(int frame, std::shared_ptr<const RgbImage>* out)>& frame_image,
    const EditOptions& options, MediaQuadStats* stats);

struct MediaMeshStats {
  uint32_t object = 0;
  uint64_t samples = 0;  // written, all frames
  uint64_t per_frame = 0;
};

// Samples the mesh's surface on every frame of [first_frame, last_frame]: each triangle
// is cut into m x m similar sub-triangles (edges up to 1.5 spacing_m: about one sample per
// spacing_m^2 of surface, where options.map puts it) and
// each gets one sample at its centroid, with tangents along its two edges (so the splats
// cover it) and the face's outward normal. Its colour is `texture` averaged in linear
// light over the sub-triangle's texture footprint when a texture is given (the mesh must
// then have uv: InvalidArgument otherwise), else `colour` (sRGB). Deterministic; ids,
// object, label and options.map / options.animate as insert_media_quad.
Status insert_media_mesh(Store* dest, const TriangleMesh& mesh, const uint8_t colour[3],
                         const RgbImage* texture, const MediaQuadOptions& media,
                         const EditOptions& options, MediaMeshStats* stats);

}  // namespace hv
