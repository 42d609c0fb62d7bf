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
  float position[3];   // x, y, z in scene units (see StoreOptions::units_per_metre)
  float t;             // time in seconds (frame index / fps for captured samples)
  float t1[3];         // tangent along +u: one pixel's footprint, Eq. (1)
  float t2[3];         // tangent along +v, Eq. (2)
  float normal[3];     // unit normal, normalised t1 x t2 facing the camera: see derive_normal()
  uint8_t colour[3];   // sRGB 8-bit
  uint8_t flags;       // kFlag* bits below
  uint16_t camera;     // index of the capture camera that produced the sample
  uint16_t reserved;   // zero; keeps the struct 4-byte aligned
  uint32_t label;      // object label from the capture (ground-truth id for synthetic footage)
  uint32_t selection;  // selection bits, one per named selection (ops/)
  uint32_t object;     // edited object (index into the store's object table); 0: as captured
  uint64_t id;         // stable identity: survives transforms, unique after paste and clone

  std::string to_string() const;
};

static_assert(sizeof(Hypersurfel) == 80, "no padding: operator== compares bytes");

// Sample identity (Hypersurfel::id). A captured sample's id is its provenance: the frame,
// capture camera and pixel it came from, so ingest gives the same ids on any run. A
// sample made by paste or clone gets the next id of the store's counter with the top bit
// set. Either way the id never changes after: transforms keep it.
constexpr uint64_t kIdMadeByEdit = uint64_t{1} << 63;
constexpr int kIdPixelBits = 25, kIdCameraBits = 10, kIdFrameBits = 28;
constexpr uint64_t kIdMaxPixels = uint64_t{1} << kIdPixelBits;    // 33.5 M pixels an image
constexpr uint64_t kIdMaxCameras = uint64_t{1} << kIdCameraBits;  // 1024 cameras
constexpr uint64_t kIdMaxFrames = uint64_t{1} << kIdFrameBits;    // 268 M frames
inline uint64_t provenance_id(uint64_t frame, uint64_t camera, uint64_t pixel) {
  return frame << (kIdPixelBits + kIdCameraBits) | camera << kIdPixelBits | pixel;
}
// The id that samples of tile blocks written before ids were stored (block version 1)
// read with: a hash of position, time and camera (what selections used then).
uint64_t legacy_sample_id(const Hypersurfel& s);

// Hypersurfel::flags bits.
constexpr uint8_t kFlagBoundary = 1u << 0;    // next to a depth discontinuity or hole (matting)
constexpr uint8_t kFlagMerged = 1u << 1;      // kept by cross-camera redundancy reduction
constexpr uint8_t kFlagNormalFlip = 1u << 2;  // normal = -normalise(t1 x t2)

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
