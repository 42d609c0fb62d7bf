#pragma once
// Shadow mapping (paper Sect. 5, after Williams [26]): inserted and edited objects cast
// shadows onto the scene. A shadow map is splatted from the light with the same EWA
// z-buffer as the view (render/splat.h), holding only the casters (by default the
// samples of edited or inserted objects, object != 0: the captured footage carries its
// own shadows already); a point light has a cube map of six. Map and view take a pixel's
// depth as its nearest surface (the nearer of the blended front layer's and the nearest
// core's: at a silhouette the blended depth lies between the surfaces). Each pixel of the
// view is taken back to the scene by it and looked up in the map; percentage-closer
// filtering over the texels around it, with a slope-scaled bias (the receiver's light
// depth change per texel and per view pixel; no acne), gives the fraction in shadow,
// which darkens the pixel by `strength` and is kept in Image::shadow (the EXR's `shadow`
// channel) for grading.
// Plain functions; thread-safe (no shared state).

#include <Eigen/Core>
#include <vector>

#include "render/image.h"
#include "render/splat.h"

namespace hv {

struct ShadowLight {
  enum class Kind { kDirectional, kSpot, kPoint };
  Kind kind = Kind::kDirectional;
  Eigen::Vector3d direction =
      Eigen::Vector3d(0, -1, 0);                        // where the light travels (spot: its axis)
  Eigen::Vector3d position = Eigen::Vector3d(0, 3, 0);  // spot and point: where it is
  double spot_angle_deg = 45;                           // spot: half-angle of the cone
  double strength = 0.6;  // a fully shadowed pixel keeps 1 - strength of its light
  Eigen::Vector3d colour =
      Eigen::Vector3d::Ones();  // linear RGB of the light: a shadow takes strength x colour
};

struct ShadowOptions {
  int map_size = 1024;    // texels along each side of the shadow map
  double bias = 0.02;     // scene units a receiver must lie behind the caster (acne)
  int pcf_radius = 1;     // percentage-closer filter over (2r + 1)^2 texels (soft edges)
  bool all_cast = false;  // every sample casts, the captured scene included
};

// Darkens `view` (rendered from `camera` from the same samples, with
// SplatOptions::keep_nearest_depth) where the light's casters hide the surface it shows,
// and fills view->shadow (0: lit, up to strength: dark). Nothing changes where no caster
// shadows the pixel.
void apply_shadows(const std::vector<SliceSample>& samples, const Camera& camera,
                   const ShadowLight& light, const ShadowOptions& options,
                   const SplatOptions& splat, Image* view);

// Bytes shadows need beyond the view's own render (the map; a point light's six).
size_t shadow_work_bytes(const ShadowOptions& options, ShadowLight::Kind kind);

}  // namespace hv
