#pragma once
// Hypersurfel: one point sample of the video hypervolume (paper Sect. 2).
// Position p = (x, y, z, t); the 4D Gaussian is spanned by t1, t2 (spatial tangents,
// their time component is zero), t3 = 0 and t4 = (0, 0, 0, dt) where dt = 1/fps is a
// store-wide constant, so t3 and t4 are not stored per sample.
// Plain data: copy freely; no invariants beyond those documented per field.

#include <cstdint>
#include <string>

namespace hv {

struct Hypersurfel {
  float position[3];  // x, y, z in scene units (see StoreOptions::units_per_metre)
  float t;            // time in seconds (frame index / fps for captured samples)
  float t1[3];        // tangent along +u: one pixel's footprint, Eq. (1)
  float t2[3];        // tangent along +v, Eq. (2)
  float normal[3];    // unit normal, normalised t1 x t2 facing the camera: see derive_normal()
  uint8_t colour[3];  // sRGB 8-bit
  uint8_t flags;      // kFlag* bits below
  uint16_t camera;    // index of the capture camera that produced the sample
  uint16_t reserved;  // zero; keeps the struct 4-byte aligned
  uint32_t label;     // object label from the capture (ground-truth id for synthetic footage)
  uint32_t selection; // selection bits, one per named selection (ops/)

  std::string to_string() const;
};

static_assert(sizeof(Hypersurfel) == 68, "Hypersurfel layout is part of the tile format");

// Hypersurfel::flags bits.
constexpr uint8_t kFlagBoundary = 1u << 0;   // next to a depth discontinuity or hole (matting)
constexpr uint8_t kFlagMerged = 1u << 1;     // kept by cross-camera redundancy reduction
constexpr uint8_t kFlagNormalFlip = 1u << 2; // normal = -normalise(t1 x t2)

// The normal of a hypersurfel is not free data: it is normalise(t1 x t2), negated when
// kFlagNormalFlip is set. Everything that sets tangents calls this, in float, so the
// store can derive the normal on decode instead of storing it (docs/format/store.md).
inline void derive_normal(Hypersurfel* s) {
  const float* a = s->t1;
  const float* b = s->t2;
  float n[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
  const float len = __builtin_sqrtf(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  const float k = len > 0 ? ((s->flags & kFlagNormalFlip) ? -1.0f : 1.0f) / len : 0.0f;
  for (int i = 0; i < 3; ++i) s->normal[i] = n[i] * k;
}

bool operator==(const Hypersurfel& a, const Hypersurfel& b);
inline bool operator!=(const Hypersurfel& a, const Hypersurfel& b) { return !(a == b); }

}  // namespace hv
