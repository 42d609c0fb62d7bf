#pragma once
// EWA surface splatting on the CPU (paper Sect. 6, after Zwicker et al. 2001).
//
// Each slice sample is a 3D Gaussian (p', V'). Through the pinhole camera its screen
// covariance is S = h^2 J V' J^T + l I, with J the Jacobian of the projection at p', h
// the splat scale and l the low-pass filter variance (px^2). Pixels within `cutoff`
// standard deviations get weight w = exp(-r^2 / 2), r^2 = d^T S^-1 d, four pixels of a row
// at a time, exp by a polynomial good to 2e-7 that gives the same bits in every lane and
// on every machine (render/src/float4.h).
//
// Colour is blended with the sharper weights w^colour_power (a Gaussian sqrt(colour_power)
// narrower), coverage, alpha and depth with w: a pixel's colour comes mostly from the
// samples nearest it while holes close as wide as before (docs/rendering.md has the
// measured trade; 1 blends colour with w). For powers that are multiples of 1/4 both
// weights come from one exp, t = exp(-r^2 / 8): w = t^4, w^colour_power = t^(4 power).
//
// Visibility: per pixel, the nearest depth among splats whose core (r <= 1) covers it;
// splats within depth_tolerance of it form the front layer, the rest the back layer.
// Each layer's colour is its weighted mean. Boundary matting: samples flagged
// kFlagBoundary carry alpha `boundary_alpha`, so the front layer's alpha falls at
// silhouettes and it is composited over the back layer (front over back), then over
// transparent black. A layer's coverage ramps alpha to 0 where its weights fade out.
//
// View-dependent texturing (unstructured lumigraph rendering [4]): when the capture
// cameras' centres are given, a sample's colour, alpha and coverage weight is
// ((a_min + 0.1 deg) / (a + 0.1 deg))^view_power, with a the angle, seen from the sample,
// between its capture camera and the virtual camera, and a_min the smallest such angle
// among the cores forming the pixel's visible surface. Free space: where the best-placed
// camera behind that surface saw the far surface along a line of sight within a pixel
// of the front's place, and has no sample in the front, the front samples are dropped
// from the pixel (docs/rendering.md). A cutout (draw_selection) draws the selection's
// samples alone and keeps the others as that evidence: another camera's samples of the
// object that overshoot its silhouette stay out of the pixels a camera saw the wall
// through, as they would in the whole scene.
//
// Work is split into screen tiles rendered in parallel (TBB); each tile visits its
// splats in input order, so the result is the same at any thread count.

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "ops/slice.h"
#include "render/image.h"
#include "store/model/camera.h"

namespace hv {

struct SplatOptions {
  double splat_scale = 0.35;      // h: Gaussian std-dev per unit of the sample's tangents
  double lowpass = 0.1;           // l: low-pass filter variance, px^2
  double cutoff = 2.5;            // splat extent in standard deviations (docs/rendering.md)
  double depth_tolerance = 0.03;  // front layer: z <= z_min (1 + tolerance)
  // The visible surface at a pixel is the nearest splat whose ellipse r <= surface_radius
  // (standard deviations) covers it: its "core" (docs/rendering.md, "Visible surface").
  // Samples lie 1 / splat_scale = 2.9 standard deviations apart, so a core of 1 left gaps
  // between a magnified surface's splats, through which farther cores won the pixel (a
  // sphere seen 1.9 px a sample showed its far side at 65 % of its pixels); from 2.02 (half
  // a grid's diagonal) a regularly sampled surface has none.
  double surface_radius = 2.0;
  double boundary_alpha = 0.75;  // alpha of kFlagBoundary samples (1 disables matting)
  double coverage_weight = 0.5;  // weight sum at which a layer is fully opaque
  double max_radius_px = 64;     // larger splats are clamped (near-camera samples)
  int tile_px = 64;              // screen tiles rendered in parallel
  std::vector<Eigen::Vector3d>
      camera_centres;  // capture cameras by index; empty: no view weighting
  // By object id (SliceSample::object): the map from an edited object's place back to
  // where it was captured, so a rotated object is weighted by its original orientation
  // (Sect. 6). Identity for object 0 or ids past the end; all zeros: no capture cameras
  // of this store saw it (pasted from another), so no view weighting.
  std::vector<Eigen::Matrix4d> object_to_capture;
  // By capture camera, beside camera_centres: the standard deviation of its depth as a
  // fraction of the distance along its ray (capture.md's depth_error; empty or 0: depth
  // trusted). A sample's footprint gains that uncertainty along its capture ray, as the
  // view sees it: nothing at the capture camera's own view, where the ray is a point,
  // and the colour spread along the epipolar line elsewhere (docs/rendering.md).
  std::vector<double> depth_error;
  double view_power =
      2.0;  // view weighting ((a_min + 0.1 deg) / (a + 0.1 deg))^power (below), 0 to 8
  double colour_power = 1.25;       // colour is blended with weights w^colour_power (below)
  int threads = 0;                  // 0: all cores
  bool keep_nearest_depth = false;  // fill Image::z_nearest (shadow lookups)
  // Non-zero: a cutout. Only samples with (selection & draw_selection) != 0 are drawn;
  // the others are evidence of free space alone: behind a drawn surface they take part in
  // the free-space rule, and they never draw, occlude or weight a pixel.
  uint32_t draw_selection = 0;
  bool draws(const SliceSample& s) const {
    return draw_selection == 0 || (s.selection & draw_selection) != 0;
  }
};

struct SplatStats {
  uint64_t splats = 0;
  uint64_t culled = 0;     // behind the camera or outside the image
  uint64_t fragments = 0;  // splat-pixel evaluations
  double seconds = 0;
};

// splat_render's per-sample working memory (projected splats, screen-tile bins), kept
// from one call to the next: a caller rendering frame after frame passes the same one, so
// its pages are faulted in once, not every frame (docs/PERFORMANCE.md, "Splatting"). One
// call at a time.
class SplatScratch {
 public:
  SplatScratch();
  ~SplatScratch();
  SplatScratch(SplatScratch&&) noexcept;
  SplatScratch& operator=(SplatScratch&&) noexcept;
  struct Buffers;
  Buffers& buffers() { return *b_; }

 private:
  std::unique_ptr<Buffers> b_;
};

// Renders `samples` (positions in the camera's world) into `out` (resized to the camera).
// `scratch`: working memory to reuse (nullptr: allocated for this call).
void splat_render(const std::vector<SliceSample>& samples, const Camera& camera,
                  const SplatOptions& options, Image* out, SplatStats* stats,
                  SplatScratch* scratch = nullptr);

// splat_render's working memory per sample besides the sample itself: its projection and
// screen-tile bin entries (a splat meets about 1.3 tiles; 2 counted). Per-pixel memory
// is the Image's and one screen tile's per thread (about 0.5 MiB at 64-pixel tiles, kept
// in the SplatScratch from call to call).
size_t splat_bytes_per_sample();

}  // namespace hv
