// Tile block encoding: docs/format/store.md, section "Tile block".
#include "store/tile_codec.h"

#define ZSTD_STATIC_LINKING_ONLY  // ZSTD_c_literalCompressionMode (zstd 1.5: experimental)
#include <zstd.h>

#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstring>

#include "store/src/byte_shuffle.h"
#include "store/src/coding.h"
#include "store/src/crc.h"

namespace hv {
namespace {

// One zstd context per thread, reused: ZSTD_compress/ZSTD_decompress make and free one
// per call, which cost more than compressing a small column (same output either way).
struct ZstdContexts {
  ZSTD_CCtx* c = ZSTD_createCCtx();
  ZSTD_DCtx* d = ZSTD_createDCtx();
  ~ZstdContexts() {
    ZSTD_freeCCtx(c);
    ZSTD_freeDCtx(d);
  }
};
ZstdContexts& zstd_contexts() {
  thread_local ZstdContexts contexts;
  return contexts;
}
ZSTD_CCtx* compress_context() { return zstd_contexts().c; }

// Compresses one column at `level`. A lossless position column's literals are stored as
// they are, not Huffman-coded: its bytes are the float mantissas' noise, where Huffman
// gains nothing (8.72 B a sample either way on the synthetic capture, 4.82 / 4.83 on
// MSR) and took half the column's time (docs/PERFORMANCE.md, "Ingest"). The decoder
// reads either; if the zstd at hand lacks the parameter, the column is coded as any other.
// Appends the compressed bytes to *out and returns how many (`comp` is scratch).
size_t compress_column(std::string_view raw, int level, bool huffman_literals, std::string* comp,
                       std::string* out) {
  ZSTD_CCtx* cc = compress_context();
  ZSTD_CCtx_reset(cc, ZSTD_reset_session_and_parameters);
  ZSTD_CCtx_setParameter(cc, ZSTD_c_compressionLevel, level);
  if (!huffman_literals) ZSTD_CCtx_setParameter(cc, ZSTD_c_literalCompressionMode, ZSTD_ps_disable);
  const size_t bound = ZSTD_compressBound(raw.size());
  if (comp->size() < bound) comp->resize(bound);
  const size_t z = ZSTD_compress2(cc, comp->data(), bound, raw.data(), raw.size());
  const size_t got = ZSTD_isError(z) ? 0 : z;
  out->append(comp->data(), got);
  return got;
}
ZSTD_DCtx* decompress_context() { return zstd_contexts().d; }

constexpr uint32_t kBlockMagic = 0x31545648;  // "HVT1"
// 1: normals derived, not stored (column 4 unused). 2: object and id columns.
// 3: tangents as depth slopes and residuals against their camera's prediction.
// 4: the residuals sparse where at least half are zero (a lane mask a sample, then the
// nonzero ones).
constexpr uint16_t kBlockVersion = 4;

// How a column's raw bytes are made from the samples.
enum class Kind : uint8_t {
  kField,      // a Hypersurfel field, lanes byte-shuffled
  kDelta,      // u64 lanes stored as zigzag deltas of the previous sample's, shuffled
  kBasis,      // the camera terms the tangent prediction used (not per sample)
  kSlopes,     // 2 x f32 per sample: the depth slopes g1, g2 of the tangent prediction
  kResiduals,  // 6 x u32 per sample: zigzag(bits(t) - bits(prediction)), shuffled
  kRay,        // lossy codec: 4 x u32 per sample, the position as its camera sees it
};

// One attribute column: where it lives in Hypersurfel, its size and lane width.
struct Column {
  uint8_t id;
  size_t offset;
  size_t size;   // bytes per surfel in memory (raw bytes per surfel for kSlopes/kResiduals)
  size_t width;  // bytes per scalar lane (shuffle granularity)
  Kind kind = Kind::kField;
};

// Block versions 1 and 2 (read only): tangents as plain floats.
const Column kColumnsV2[] = {
    {0, offsetof(Hypersurfel, position), 12, 4},
    {1, offsetof(Hypersurfel, t), 4, 4},
    {2, offsetof(Hypersurfel, t1), 12, 4},
    {3, offsetof(Hypersurfel, t2), 12, 4},
    {5, offsetof(Hypersurfel, colour), 3, 1},
    {6, offsetof(Hypersurfel, flags), 1, 1},
    {7, offsetof(Hypersurfel, camera), 2, 2},
    {8, offsetof(Hypersurfel, label), 4, 4},
    {9, offsetof(Hypersurfel, selection), 4, 4},
    {10, offsetof(Hypersurfel, object), 4, 4},
    {11, offsetof(Hypersurfel, id), 8, 8, Kind::kDelta},
};
constexpr size_t kNumColumnsV1 = 9;  // block version 1: no object, no id
constexpr size_t kNumColumnsV2 = sizeof(kColumnsV2) / sizeof(kColumnsV2[0]);

// Block version 3 (written). The tangent columns come after position and camera, which
// their prediction reads.
const Column kColumnsV3[] = {
    {0, offsetof(Hypersurfel, position), 12, 4},
    {1, offsetof(Hypersurfel, t), 4, 4},
    {5, offsetof(Hypersurfel, colour), 3, 1},
    {6, offsetof(Hypersurfel, flags), 1, 1},
    {7, offsetof(Hypersurfel, camera), 2, 2},
    {8, offsetof(Hypersurfel, label), 4, 4},
    {9, offsetof(Hypersurfel, selection), 4, 4},
    {10, offsetof(Hypersurfel, object), 4, 4},
    {11, offsetof(Hypersurfel, id), 8, 8, Kind::kDelta},
    {14, 0, 0, 1, Kind::kBasis},
    {12, 0, 8, 4, Kind::kSlopes},
    {13, 0, 24, 4, Kind::kResiduals},
};
constexpr size_t kNumColumnsV3 = sizeof(kColumnsV3) / sizeof(kColumnsV3[0]);

// Block version 3 with the lossy codec: column 0 holds 16-bit positions only for samples
// the ray column cannot code, the slopes are 16-bit tilt angles, and the ray column comes
// last (docs/format/store.md, "Lossy codec").
const Column kColumnsLossy[] = {
    {0, offsetof(Hypersurfel, position), 12, 4},
    {1, offsetof(Hypersurfel, t), 4, 4},
    {5, offsetof(Hypersurfel, colour), 3, 1},
    {6, offsetof(Hypersurfel, flags), 1, 1},
    {7, offsetof(Hypersurfel, camera), 2, 2},
    {8, offsetof(Hypersurfel, label), 4, 4},
    {9, offsetof(Hypersurfel, selection), 4, 4},
    {10, offsetof(Hypersurfel, object), 4, 4},
    {11, offsetof(Hypersurfel, id), 8, 8, Kind::kDelta},
    {14, 0, 0, 1, Kind::kBasis},
    {12, 0, 4, 2, Kind::kSlopes},
    {13, 0, 24, 4, Kind::kResiduals},
    {15, 0, 16, 4, Kind::kRay},
};
constexpr size_t kNumColumnsLossy = sizeof(kColumnsLossy) / sizeof(kColumnsLossy[0]);

// ---- Tangent prediction (docs/format/store.md, "Tangent prediction") ----------------
// Eq. (1): t1 = (d + du) r(u+1, v) - d r(u, v), with r(u+1, v) = r(u, v) + a_u, a_u the first
// column of R^T K^-1 and d r(u, v) = x - c. So t1 = (g / d)(x - c) + (g + d) a_u with g = du,
// the depth slope, and d = z . (x - c) the depth along the optical axis z; as z . a_u = 0,
// g = z . t1. Eq. (2) likewise with a_v. The prediction is computed in double with
// contraction off (store/CMakeLists.txt), so every build predicts the same bits; the
// residual makes the stored tangent exact whatever the camera model (distortion, edits).
struct CameraTerms {
  uint16_t camera = 0;
  double c[3], z[3], a[2][3];  // centre, optical axis, a_u and a_v (world)
  double r0[3];                // the ray of pixel (0, 0), R^T K^-1 (0, 0, 1): lossy blocks only
  double to_pixel[3][3];       // (R^T K^-1)^-1: world offset to (u d, v d, d); encoder only
  double a_norm[2];            // abs(a_u), abs(a_v): lossy codec, not stored
  void set_norms() {
    for (int w = 0; w < 2; ++w)
      a_norm[w] = std::sqrt(a[w][0] * a[w][0] + a[w][1] * a[w][1] + a[w][2] * a[w][2]);
  }
};
constexpr size_t kCameraTermsBytes = 2 + 12 * 8;
constexpr size_t kLossyCameraTermsBytes = 2 + 15 * 8;  // + r0

CameraTerms camera_terms(uint16_t index, const Camera& cam) {
  CameraTerms ct;
  ct.camera = index;
  // As Camera::ray() and centre() have them: r = R^T K^-1 (u, v, 1), c = -R^T t. A
  // calibration's R is orthonormal only to about 1e-4, so the axis with z . r = 1 and
  // z . a = 0 is R^-1 e_z, not R's last row.
  const Eigen::Vector3d c = cam.centre();
  const Eigen::Matrix3d a = cam.R.transpose() * cam.K.inverse();
  const Eigen::Vector3d z = cam.R.inverse().col(2);
  for (int k = 0; k < 3; ++k) {
    ct.c[k] = c[k];
    ct.z[k] = z[k];
    ct.a[0][k] = a(k, 0);
    ct.a[1][k] = a(k, 1);
    ct.r0[k] = a(k, 2);
  }
  ct.set_norms();
  const Eigen::Matrix3d inv = a.inverse();
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) ct.to_pixel[r][k] = inv(r, k);
  }
  return ct;
}

// The slope g of tangent t (which = 0: t1, 1: t2) as stored.
float tangent_slope(const CameraTerms& ct, const float t[3]) {
  return static_cast<float>(ct.z[0] * double{t[0]} + ct.z[1] * double{t[1]} +
                            ct.z[2] * double{t[2]});
}

// A sample's offset from its camera and depth, shared by its two tangents' predictions.
struct SampleRay {
  const CameraTerms* ct = nullptr;  // null: nothing predicted (no camera, or depth 0 or not finite)
  double xc[3];
  double d;
};
SampleRay sample_ray(const CameraTerms* ct, const float position[3]) {
  SampleRay s;
  if (!ct) return s;
  for (int k = 0; k < 3; ++k) s.xc[k] = double{position[k]} - ct->c[k];
  s.d = ct->z[0] * s.xc[0] + ct->z[1] * s.xc[1] + ct->z[2] * s.xc[2];
  if (std::abs(s.d) > 0 && std::isfinite(s.d)) s.ct = ct;
  return s;
}

void predict_tangent(const SampleRay& s, int which, float g, float out[3]) {
  out[0] = out[1] = out[2] = 0.0f;
  if (!s.ct || !std::isfinite(g)) return;
  const double q = g / s.d, r = g + s.d;
  for (int k = 0; k < 3; ++k) out[k] = static_cast<float>(q * s.xc[k] + r * s.ct->a[which][k]);
}

void predict_tangent(const CameraTerms* ct, const float position[3], int which, float g,
                     float out[3]) {
  predict_tangent(sample_ray(ct, position), which, g, out);
}

// ---- The lossy codec (docs/format/store.md, "Lossy codec") --------------------------
// A captured sample lies on its pixel's ray, x = c + d r(u, v) (Eq. 1-2 with t1, t2 its
// neighbours): it is coded as its depth d along the optical axis, in steps of
// cell_size / kDepthSteps, and its continuous pixel (u, v), in 1 / kPixelSteps of a
// pixel, as deltas of the previous sample's codes (a row of pixels gives constant deltas).
// A tangent whose camera predicts it (within kTangentTolerance) keeps only its depth
// slope, as the tilt angle atan(g / (d |a|)) in kAngleSteps a quarter turn; any other
// keeps its exact residual bits, as in the lossless codec.
constexpr double kDepthSteps =
    8192;  // 61 µm on 0.5 m tiles: far below depth noise (docs/PERFORMANCE.md, "Codec")
constexpr double kPixelSteps = 256;
constexpr double kAngleSteps =
    511;  // 0.18 degrees; codes -510..510 (the 90 degrees themselves are left out)
constexpr double kTangentTolerance = 1.0 / 1024;  // of the tangent's largest component
constexpr double kCodeLimit = 1 << 30;
constexpr double kMaxRaySquared = 16;  // |x - c| <= 4 d
constexpr double kHalfPi = 1.57079632679489661923;

// The codes (depth, u, v) of x as camera `ct` sees it; false if it is not in front of it.
bool ray_codes(const CameraTerms& ct, double depth_step, const float x[3], int32_t code[3]) {
  double xc[3], p[3];
  for (int k = 0; k < 3; ++k) xc[k] = double{x[k]} - ct.c[k];
  for (int r = 0; r < 3; ++r)
    p[r] = ct.to_pixel[r][0] * xc[0] + ct.to_pixel[r][1] * xc[1] + ct.to_pixel[r][2] * xc[2];
  const double d = ct.z[0] * xc[0] + ct.z[1] * xc[1] + ct.z[2] * xc[2];
  if (!(d > 0) || !(p[2] > 0) || !std::isfinite(d) || !std::isfinite(p[0]) || !std::isfinite(p[1]))
    return false;
  // Far off the axis a depth step moves the point |r| steps along the ray: such points
  // (more than 75 degrees off it; no camera's image reaches there) go as 16-bit.
  if (xc[0] * xc[0] + xc[1] * xc[1] + xc[2] * xc[2] > kMaxRaySquared * d * d) return false;
  const double c[3] = {std::round(d / depth_step), std::round(p[0] / p[2] * kPixelSteps),
                       std::round(p[1] / p[2] * kPixelSteps)};
  if (!(c[0] >= 1 && c[0] < kCodeLimit && std::abs(c[1]) < kCodeLimit &&
        std::abs(c[2]) < kCodeLimit))
    return false;
  for (int k = 0; k < 3; ++k) code[k] = static_cast<int32_t>(c[k]);
  return true;
}

void ray_position(const CameraTerms& ct, double depth_step, const int32_t code[3], float x[3]) {
  const double d = code[0] * depth_step, u = code[1] / kPixelSteps, v = code[2] / kPixelSteps;
  for (int k = 0; k < 3; ++k)
    x[k] = static_cast<float>(ct.c[k] + d * (ct.r0[k] + u * ct.a[0][k] + v * ct.a[1][k]));
}

// d |a_which| at x: the lateral size of a pixel's step there (0: x is not in front).
double pixel_step(const CameraTerms& ct, const float x[3], int which) {
  const double d = ct.z[0] * (double{x[0]} - ct.c[0]) + ct.z[1] * (double{x[1]} - ct.c[1]) +
                   ct.z[2] * (double{x[2]} - ct.c[2]);
  return d > 0 && std::isfinite(d) ? d * ct.a_norm[which] : 0.0;
}

// tan of every tilt code's angle, so decoding calls no tan a sample.
const double* tilt_tangents() {
  static const std::vector<double> table = [] {
    std::vector<double> t(2 * static_cast<size_t>(kAngleSteps) - 1);
    for (size_t i = 0; i < t.size(); ++i)
      t[i] = std::tan((static_cast<double>(i) - (kAngleSteps - 1)) / kAngleSteps * kHalfPi);
    return t;
  }();
  return table.data() + static_cast<size_t>(kAngleSteps) - 1;
}

int16_t angle_code(float g, double step) {
  if (!(step > 0) || !std::isfinite(g)) return 0;
  const double q = std::round(std::atan(g / step) / kHalfPi * kAngleSteps);
  return static_cast<int16_t>(std::clamp(q, -(kAngleSteps - 1), kAngleSteps - 1));
}

// code in -(kAngleSteps - 1) .. kAngleSteps - 1.
float angle_slope(int16_t code, double step) {
  return step > 0 ? static_cast<float>(step * tilt_tangents()[code]) : 0.0f;
}

// True if `pred` is `t` to within the lossy codec's tolerance.
bool predicts(const float pred[3], const float t[3]) {
  const double scale =
      std::max({std::abs(double{t[0]}), std::abs(double{t[1]}), std::abs(double{t[2]})});
  if (!std::isfinite(scale)) return false;
  for (int k = 0; k < 3; ++k) {
    if (!(std::abs(double{pred[k]} - t[k]) <= kTangentTolerance * scale)) return false;
  }
  return true;
}

// The terms for `camera`, or nullptr: `terms` is sorted by camera, `hint` the last found.
const CameraTerms* find_terms(const std::vector<CameraTerms>& terms, uint16_t camera,
                              size_t* hint) {
  if (*hint < terms.size() && terms[*hint].camera == camera) return &terms[*hint];
  auto it = std::lower_bound(terms.begin(), terms.end(), camera,
                             [](const CameraTerms& t, uint16_t c) { return t.camera < c; });
  if (it == terms.end() || it->camera != camera) return nullptr;
  *hint = static_cast<size_t>(it - terms.begin());
  return &*it;
}

// Scalar `i` of `count` u32 lanes in shuffled layout (byte b of every scalar together).
void put_shuffled32(std::string* col, size_t count, size_t i, uint32_t v) {
  for (int b = 0; b < 4; ++b) (*col)[b * count + i] = static_cast<char>(v >> (8 * b));
}
// The same for u16 lanes.
void put_shuffled16(std::string* col, size_t count, size_t i, uint16_t v) {
  (*col)[i] = static_cast<char>(v & 0xff);
  (*col)[count + i] = static_cast<char>(v >> 8);
}
uint16_t get_shuffled16(std::string_view col, size_t count, size_t i) {
  return static_cast<uint16_t>(static_cast<uint8_t>(col[i]) | static_cast<uint8_t>(col[count + i])
                                                                  << 8);
}

// zstd-q16 (and the lossy codec's fallback): a coordinate as 16-bit fixed point in its
// tile, q = round((p - origin) / cell * 65535), and back.
uint16_t q16_code(float p, double origin, double cell) {
  return static_cast<uint16_t>(std::lround(std::clamp((p - origin) / cell, 0.0, 1.0) * 65535.0));
}
float q16_position(uint16_t q, double origin, double cell) {
  return static_cast<float>(origin + q / 65535.0 * cell);
}

// Ids run in scan order within a block (provenance ids grow by a pixel or a few), so
// their zigzag deltas are small numbers that shuffle into runs of zero bytes.
void delta_encode(char* raw, size_t n) {
  uint64_t prev = 0;
  for (size_t i = 0; i < n; ++i) {
    uint64_t v;
    std::memcpy(&v, raw + 8 * i, 8);
    const uint64_t z = zigzag64(v - prev);
    std::memcpy(raw + 8 * i, &z, 8);
    prev = v;
  }
}

void delta_decode(Hypersurfel* s, size_t n) {
  uint64_t prev = 0;
  for (size_t i = 0; i < n; ++i) {
    prev += unzigzag64(s[i].id);
    s[i].id = prev;
  }
}

// Sizes a scratch buffer to at least n: the buffers are never shrunk, so one that held a
// larger block is not zero-filled again (resize fills whatever it adds).
template <class C>
void grow_to(C* c, size_t n) {
  if (c->size() < n) c->resize(n);
}

// `bytes` bytes of scalars `width` wide at `in`, shuffled into out[0, bytes).
void shuffle_bytes(const char* in, size_t bytes, size_t width, char* out) {
  switch (width) {
    case 1:
      shuffle<1>(in, bytes, out);
      break;
    case 2:
      shuffle<2>(in, bytes / 2, out);
      break;
    case 4:
      shuffle<4>(in, bytes / 4, out);
      break;
    case 8:
      shuffle<8>(in, bytes / 8, out);
      break;
  }
}
std::string shuffled(const char* in, size_t bytes, size_t width) {
  std::string out(bytes, '\0');
  shuffle_bytes(in, bytes, width, out.data());
  return out;
}
template <class T>
std::string shuffled(const std::vector<T>& plain) {
  return shuffled(reinterpret_cast<const char*>(plain.data()), plain.size() * sizeof(T), sizeof(T));
}

// Drops a thread's scratch when the block it served left more than S::kMaxBytes held, so
// one large block does not keep its memory for the thread's life.
template <class S>
class ReleaseIfLarge {
 public:
  explicit ReleaseIfLarge(S& s) : s_(s) {}
  ReleaseIfLarge(const ReleaseIfLarge&) = delete;
  ReleaseIfLarge& operator=(const ReleaseIfLarge&) = delete;
  ~ReleaseIfLarge() {
    if (s_.bytes() > S::kMaxBytes) s_ = S();
  }

 private:
  S& s_;
};

// The encoder's buffers, one set a thread (as the decoder's, below): a column's gathered
// scalars, them shuffled, and its compressed bytes; never shrunk (a fresh std::string of n
// bytes is zero-filled before it is overwritten), dropped past kMaxBytes.
struct EncodeScratch {
  static constexpr size_t kMaxBytes = size_t{16} << 20;
  std::string plain, shuffled, comp;
  size_t bytes() const { return plain.capacity() + shuffled.capacity() + comp.capacity(); }
};
EncodeScratch& encode_scratch() {
  thread_local EncodeScratch scratch;
  return scratch;
}

// n scalars W wide, one a surfel from src (a field of the first), packed into dst.
template <size_t W>
void gather_lane(const char* src, size_t n, char* dst) {
  for (size_t i = 0; i < n; ++i) std::memcpy(dst + i * W, src + i * sizeof(Hypersurfel), W);
}

// Gathers one column of n surfels into raw bytes, lanes shuffled so that byte k of
// every scalar lies together (exponents with exponents): zstd then finds the runs. The
// values are gathered lane by lane (all x, then all y, ...) into the scratch and then
// shuffled; the view is of the scratch.
std::string_view gather_shuffled(const Hypersurfel* s, size_t n, const Column& c,
                                 EncodeScratch* scratch) {
  const size_t lanes = c.size / c.width, bytes = n * c.size;
  grow_to(&scratch->plain, bytes);
  grow_to(&scratch->shuffled, bytes);
  for (size_t l = 0; l < lanes; ++l) {
    char* dst = scratch->plain.data() + l * n * c.width;
    const char* src = reinterpret_cast<const char*>(s) + c.offset + l * c.width;
    switch (c.width) {
      case 1:
        gather_lane<1>(src, n, dst);
        break;
      case 2:
        gather_lane<2>(src, n, dst);
        break;
      case 4:
        gather_lane<4>(src, n, dst);
        break;
      case 8:
        gather_lane<8>(src, n, dst);
        break;
    }
  }
  shuffle_bytes(scratch->plain.data(), bytes, c.width, scratch->shuffled.data());
  return std::string_view(scratch->shuffled.data(), bytes);
}

void unshuffle32(std::string_view in, size_t count, std::vector<uint32_t>* out) {
  grow_to(out, count);
  unshuffle<4>(in.data(), count, reinterpret_cast<char*>(out->data()));
}
void unshuffle16(std::string_view in, size_t count, std::vector<uint16_t>* out) {
  grow_to(out, count);
  unshuffle<2>(in.data(), count, reinterpret_cast<char*>(out->data()));
}

// Block version 4's residual column (docs/format/store.md, "Sparse residuals"): a layout
// byte, then either (1, sparse) a byte a sample, bit l set where its lane l (t1.x, t1.y,
// t1.z, t2.x, t2.y, t2.z) is not zero, and the values so marked, lane-major (lane 0's of
// every sample, then lane 1's, ...: like values compress better together), as shuffled
// u32; or (0, dense) all 6n lanes shuffled, as block version 3 has them. Sparse where at
// least half the lanes are zero (the default codec's: a prediction exact to the bit;
// zstd codes 7.5 bytes a sample faster than 24), dense otherwise (zstd-q16's, predicted
// from quantised positions, are rarely zero). `dense` is lane-major, 6n values.
constexpr char kDenseResiduals = 0, kSparseResiduals = 1;
std::string residual_column(const std::vector<uint32_t>& dense, size_t n) {
  size_t zero = 0;
  for (uint32_t v : dense) zero += v == 0;
  if (2 * zero < dense.size()) return std::string(1, kDenseResiduals) + shuffled(dense);
  std::string mask(n, '\0');
  std::vector<uint32_t> values(6 * n + 1);
  size_t at = 0;
  for (size_t l = 0; l < 6; ++l) {  // without branches: a quarter to a third of the lanes are set
    for (size_t i = 0; i < n; ++i) {
      const uint32_t v = dense[l * n + i], set = v != 0;
      values[at] = v;
      at += set;
      mask[i] = static_cast<char>(mask[i] | set << l);
    }
  }
  values.resize(at);
  return std::string(1, kSparseResiduals) + mask + shuffled(values);
}

// The bits set in a 6-bit mask (__builtin_popcount is a call into libgcc without
// -mpopcnt: 1.3 % of a cold slice).
constexpr auto kBitsSet = [] {
  std::array<uint8_t, 64> bits{};
  for (int m = 0; m < 64; ++m)
    bits[m] = static_cast<uint8_t>(__builtin_popcount(m));  // at compile time
  return bits;
}();

// The inverse; false if the column is damaged (its size, layout byte or masks disagree).
bool dense_residuals(std::string_view column, size_t n, std::vector<uint32_t>* dense,
                     std::vector<uint32_t>* scratch) {
  if (column.empty()) return false;
  const std::string_view raw(column.data() + 1, column.size() - 1);
  if (column[0] == kDenseResiduals) {
    if (raw.size() != 24 * n) return false;
    grow_to(dense, 6 * n);
    unshuffle<4>(raw.data(), 6 * n, reinterpret_cast<char*>(dense->data()));
    return true;
  }
  if (column[0] != kSparseResiduals || raw.size() < n || (raw.size() - n) % 4 != 0) return false;
  const size_t m = (raw.size() - n) / 4;
  const auto* mask = reinterpret_cast<const uint8_t*>(raw.data());
  size_t set = 0;
  for (size_t i = 0; i < n; ++i) {
    if (mask[i] >> 6) return false;
    set += kBitsSet[mask[i]];
  }
  if (set != m) return false;
  std::vector<uint32_t>& values = *scratch;
  grow_to(&values, m + 1);
  values[m] = 0;  // one past the last, read (and masked) by the loop below
  unshuffle<4>(raw.data() + n, m, reinterpret_cast<char*>(values.data()));
  grow_to(dense, 6 * n);
  size_t at = 0;
  for (size_t l = 0; l < 6; ++l) {
    for (size_t i = 0; i < n; ++i) {
      const uint32_t bit = mask[i] >> l & 1u;
      (*dense)[l * n + i] = values[at] & (0u - bit);
      at += bit;
    }
  }
  return true;
}

// The residual column as 6n lane-major values, from either layout (dense shuffled u32
// before block version 4); false if damaged.
bool residual_lanes(uint16_t version, std::string_view raw, size_t n, std::vector<uint32_t>* dense,
                    std::vector<uint32_t>* scratch) {
  if (version >= 4) return dense_residuals(raw, n, dense, scratch);
  unshuffle32(raw, 6 * n, dense);
  return true;
}

// A field column's lanes (all x, then all y, ...) unshuffled into `plain`, then stored
// into the surfels a value at a time.
template <size_t W>
void scatter_lanes(std::string_view in, size_t n, size_t lanes, size_t offset, std::string* plain,
                   Hypersurfel* s) {
  grow_to(plain, in.size());
  unshuffle<W>(in.data(), n * lanes, plain->data());
  for (size_t l = 0; l < lanes; ++l) {
    const char* src = plain->data() + l * n * W;
    char* dst = reinterpret_cast<char*>(s) + offset + l * W;
    for (size_t i = 0; i < n; ++i) std::memcpy(dst + i * sizeof(Hypersurfel), src + i * W, W);
  }
}

// A column's scalars of `width` bytes unshuffled into `out` (lane-major, as gathered).
void unshuffle_column(std::string_view in, size_t width, std::string* out) {
  grow_to(out, in.size());
  switch (width) {
    case 1:
      unshuffle<1>(in.data(), in.size(), out->data());
      break;
    case 2:
      unshuffle<2>(in.data(), in.size() / 2, out->data());
      break;
    case 4:
      unshuffle<4>(in.data(), in.size() / 4, out->data());
      break;
    case 8:
      unshuffle<8>(in.data(), in.size() / 8, out->data());
      break;
  }
}

void scatter_shuffled(std::string_view in, size_t n, const Column& c, std::string* plain,
                      Hypersurfel* s) {
  const size_t lanes = c.size / c.width;
  switch (c.width) {
    case 1:
      scatter_lanes<1>(in, n, lanes, c.offset, plain, s);
      break;
    case 2:
      scatter_lanes<2>(in, n, lanes, c.offset, plain, s);
      break;
    case 4:
      scatter_lanes<4>(in, n, lanes, c.offset, plain, s);
      break;
    case 8:
      scatter_lanes<8>(in, n, lanes, c.offset, plain, s);
      break;
  }
}

// Positions as tile-local 16-bit fixed point (q16_code), 3n u16 lanes (all x, all y,
// all z) shuffled: the low bytes of all 3n values first, then the high bytes.
std::string gather_q16(const Hypersurfel* s, size_t n, const Grid& g, const TileKey& k) {
  double origin[3];
  g.tile_origin(k, origin);
  std::string raw(n * 6, '\0');
  for (int a = 0; a < 3; ++a) {
    for (size_t i = 0; i < n; ++i)
      put_shuffled16(&raw, 3 * n, a * n + i, q16_code(s[i].position[a], origin[a], g.cell_size));
  }
  return raw;
}

void scatter_q16(std::string_view raw, size_t n, const Grid& g, const TileKey& k, Hypersurfel* s) {
  double origin[3];
  g.tile_origin(k, origin);
  for (int a = 0; a < 3; ++a) {
    for (size_t i = 0; i < n; ++i)
      s[i].position[a] =
          q16_position(get_shuffled16(raw, 3 * n, a * n + i), origin[a], g.cell_size);
  }
}

}  // namespace

const char* codec_name(TileCodec c) {
  switch (c) {
    case TileCodec::kZstd:
      return "zstd";
    case TileCodec::kZstdQ16:
      return "zstd-q16";
    case TileCodec::kZstdLossy:
      return "lossy";
  }
  return "unknown";
}

bool parse_codec(const std::string& name, TileCodec* out) {
  if (name == "zstd") {
    *out = TileCodec::kZstd;
  } else if (name == "zstd-q16") {
    *out = TileCodec::kZstdQ16;
  } else if (name == "lossy") {
    *out = TileCodec::kZstdLossy;
  } else {
    return false;
  }
  return true;
}

double codec_position_error(const Grid& grid, TileCodec codec) {
  if (codec == TileCodec::kZstdQ16) return 0.5 * grid.cell_size / 65535.0;
  if (codec == TileCodec::kZstdLossy) return 0.5 * grid.cell_size / kDepthSteps;
  return 0.0;
}

namespace {

// The lossy codec's per-sample columns (docs/format/store.md, "Lossy codec"), from the
// positions as the decoder will see them (`decoded`, filled here).
struct LossyColumns {
  std::string q16, slopes, residuals, ray;
};
LossyColumns lossy_columns(const Hypersurfel* surfels, size_t n, const Grid& grid,
                           const TileKey& key, const std::vector<CameraTerms>& terms,
                           std::vector<Hypersurfel>* decoded) {
  LossyColumns lc;
  lc.q16.assign(n * 6, '\0');
  lc.slopes.assign(n * 4, '\0');
  std::vector<uint32_t> residual_bits(6 * n);
  lc.ray.assign(n * 16, '\0');
  const double depth_step = grid.cell_size / kDepthSteps;
  decoded->assign(surfels, surfels + n);
  double origin[3];
  grid.tile_origin(key, origin);
  int32_t prev[3] = {0, 0, 0};
  size_t hint = 0;
  for (size_t i = 0; i < n; ++i) {
    const Hypersurfel& h = surfels[i];
    Hypersurfel& out = (*decoded)[i];
    const CameraTerms* ct = find_terms(terms, h.camera, &hint);
    int32_t code[3];
    if (ct && ray_codes(*ct, depth_step, h.position, code)) {
      put_shuffled32(&lc.ray, 4 * n, i, 1);
      for (int k = 0; k < 3; ++k) {
        put_shuffled32(&lc.ray, 4 * n, (k + 1) * n + i,
                       zigzag32(static_cast<uint32_t>(code[k]) - static_cast<uint32_t>(prev[k])));
        prev[k] = code[k];
      }
      ray_position(*ct, depth_step, code, out.position);
    } else {  // behind its camera, or no camera: 16 bits an axis in the tile, as zstd-q16
      for (int a = 0; a < 3; ++a) {
        const uint16_t q = q16_code(h.position[a], origin[a], grid.cell_size);
        put_shuffled16(&lc.q16, 3 * n, a * n + i, q);
        out.position[a] = q16_position(q, origin[a], grid.cell_size);
      }
    }
    for (int which = 0; which < 2; ++which) {
      const float* t = which == 0 ? h.t1 : h.t2;
      float* t_out = which == 0 ? out.t1 : out.t2;
      const double step = ct ? pixel_step(*ct, out.position, which) : 0.0;
      const float g = ct ? tangent_slope(*ct, t) : 0.0f;
      const int16_t q = angle_code(g, step);
      const float g_stored = angle_slope(q, step);
      put_shuffled16(&lc.slopes, 2 * n, which * n + i, static_cast<uint16_t>(q));
      float exact[3], pred[3];
      predict_tangent(ct, out.position, which, g, exact);
      predict_tangent(ct, out.position, which, g_stored, pred);
      const bool predicted = ct && step > 0 && predicts(exact, t);
      for (int k = 0; k < 3; ++k) {
        const uint32_t r = predicted ? 0u : float_bits(t[k]) - float_bits(pred[k]);
        residual_bits[(3 * which + k) * n + i] = zigzag32(r);
        t_out[k] = bits_float(float_bits(pred[k]) + r);
      }
    }
    derive_normal(&out);
  }
  lc.residuals = residual_column(residual_bits, n);
  return lc;
}

}  // namespace

EncodedBlock encode_tile_block(const Grid& grid, TileCodec codec, int level, const TileKey& key,
                               const Hypersurfel* surfels, size_t n,
                               const std::vector<Camera>& rig) {
  EncodedBlock b;
  b.key = key;
  b.count = static_cast<uint32_t>(n);
  std::vector<uint16_t> cameras;  // the rig cameras the block's samples came from, sorted
  for (size_t i = 0; i < n; ++i) {
    b.selection_bits |= surfels[i].selection;
    if (surfels[i].camera < rig.size() &&
        (cameras.empty() || cameras.back() != surfels[i].camera)) {
      cameras.push_back(surfels[i].camera);
    }
  }
  std::sort(cameras.begin(), cameras.end());
  cameras.erase(std::unique(cameras.begin(), cameras.end()), cameras.end());
  std::vector<CameraTerms> terms;
  for (uint16_t c : cameras) terms.push_back(camera_terms(c, rig[c]));
  const bool lossy = codec == TileCodec::kZstdLossy;
  const Column* columns = lossy ? kColumnsLossy : kColumnsV3;
  const size_t ncol = lossy ? kNumColumnsLossy : kNumColumnsV3;

  // The decoder predicts from the positions it decodes: with zstd-q16, the quantised ones.
  std::string q16, slopes, residuals, ray;
  std::vector<Hypersurfel> quantised;
  if (codec == TileCodec::kZstdQ16) {
    q16 = gather_q16(surfels, n, grid, key);
    quantised.resize(n);
    scatter_q16(q16, n, grid, key, quantised.data());
  }
  if (lossy) {
    LossyColumns lc = lossy_columns(surfels, n, grid, key, terms, &quantised);
    q16 = std::move(lc.q16);
    slopes = std::move(lc.slopes);
    residuals = std::move(lc.residuals);
    ray = std::move(lc.ray);
  } else {
    // Slopes and residuals, lane-major (all g1, then all g2; t1.x ... t2.z), then shuffled.
    std::vector<uint32_t> slope_bits(2 * n), residual_bits(6 * n);
    size_t hint = 0;
    for (size_t i = 0; i < n; ++i) {
      const Hypersurfel& h = surfels[i];
      const float* position = quantised.empty() ? h.position : quantised[i].position;
      const CameraTerms* ct = find_terms(terms, h.camera, &hint);
      for (int which = 0; which < 2; ++which) {
        const float* t = which == 0 ? h.t1 : h.t2;
        const float g = ct ? tangent_slope(*ct, t) : 0.0f;
        float pred[3];
        predict_tangent(ct, position, which, g, pred);
        slope_bits[which * n + i] = float_bits(g);
        for (int k = 0; k < 3; ++k) {
          residual_bits[(3 * which + k) * n + i] = zigzag32(float_bits(t[k]) - float_bits(pred[k]));
        }
      }
    }
    slopes = shuffled(slope_bits);
    residuals = residual_column(residual_bits, n);
  }
  // The bounds are of the positions as they decode, so a reader culling by them finds
  // every sample of a quantising codec too.
  for (size_t i = 0; i < n; ++i) {
    const float* x = quantised.empty() ? surfels[i].position : quantised[i].position;
    const float p[4] = {x[0], x[1], x[2], surfels[i].t};
    b.bounds.extend(p);
  }

  std::string& out = b.bytes;
  put_fixed32(&out, kBlockMagic);
  put_fixed16(&out, kBlockVersion);
  out.push_back(static_cast<char>(codec));
  out.push_back(static_cast<char>(ncol));
  put_fixed32(&out, static_cast<uint32_t>(key.x));
  put_fixed32(&out, static_cast<uint32_t>(key.y));
  put_fixed32(&out, static_cast<uint32_t>(key.z));
  put_fixed32(&out, static_cast<uint32_t>(key.t));
  put_fixed32(&out, b.count);

  EncodeScratch& scratch = encode_scratch();
  const ReleaseIfLarge<EncodeScratch> release(scratch);
  // The payloads follow the directory; each column's sizes go into it as it is written.
  const size_t dir_pos = out.size();
  out.resize(out.size() + ncol * 12);
  std::string basis;
  for (size_t ci = 0; ci < ncol; ++ci) {
    const Column& c = columns[ci];
    std::string_view raw;
    if (c.id == 0 && codec != TileCodec::kZstd) {
      raw = q16;
    } else if (c.kind == Kind::kDelta) {
      grow_to(&scratch.plain, n * 8);
      grow_to(&scratch.shuffled, n * 8);
      gather_lane<8>(reinterpret_cast<const char*>(surfels) + c.offset, n, scratch.plain.data());
      delta_encode(scratch.plain.data(), n);
      shuffle_bytes(scratch.plain.data(), n * 8, c.width, scratch.shuffled.data());
      raw = std::string_view(scratch.shuffled.data(), n * 8);
    } else if (c.kind == Kind::kBasis) {
      for (const CameraTerms& ct : terms) {
        put_fixed16(&basis, ct.camera);
        for (const double* v : {ct.c, ct.z, ct.a[0], ct.a[1]}) {
          for (int k = 0; k < 3; ++k) put_fixed64(&basis, same_bits<uint64_t>(v[k]));
        }
        if (lossy) {
          for (int k = 0; k < 3; ++k) put_fixed64(&basis, same_bits<uint64_t>(ct.r0[k]));
        }
      }
      raw = basis;
    } else if (c.kind == Kind::kSlopes) {
      raw = slopes;
    } else if (c.kind == Kind::kResiduals) {
      raw = residuals;
    } else if (c.kind == Kind::kRay) {
      raw = ray;
    } else {
      raw = gather_shuffled(surfels, n, c, &scratch);
    }
    const size_t comp =
        compress_column(raw, level, !(c.id == 0 && codec == TileCodec::kZstd), &scratch.comp, &out);
    char* d = &out[dir_pos + ci * 12];
    d[0] = static_cast<char>(c.id);
    d[1] = d[2] = d[3] = 0;
    encode_fixed32(d + 4, static_cast<uint32_t>(raw.size()));
    encode_fixed32(d + 8, static_cast<uint32_t>(comp));
  }
  put_fixed32(&out, crc32_of(out.data(), out.size()));
  return b;
}

namespace {

template <class T>
T load(const std::string& column, size_t i) {
  T v;
  std::memcpy(&v, column.data() + i * sizeof(T), sizeof(T));
  return v;
}

// Sample i's tangents (block versions 3 and 4, lossless codecs): its camera's prediction from
// the stored slope, plus the stored residual; then its normal.
void lossless_tangents(const SampleRay& sr, const std::vector<uint32_t>& slope_bits,
                       const std::vector<uint32_t>& residual_bits, size_t n, size_t i,
                       Hypersurfel* h) {
  for (int which = 0; which < 2; ++which) {
    float* t = which == 0 ? h->t1 : h->t2;
    float pred[3];
    predict_tangent(sr, which, bits_float(slope_bits[which * n + i]), pred);
    for (int k = 0; k < 3; ++k)
      t[k] = bits_float(float_bits(pred[k]) + unzigzag32(residual_bits[(3 * which + k) * n + i]));
  }
  derive_normal(h);  // not stored: see hypersurfel.h
}

// Block versions 3 and 4, lossless (the default): every sample written whole, in one pass over
// the unshuffled columns (`plain`, by column id). Storing each column into the samples in a
// pass of its own touched every sample's cache lines once a lane (13 times), and was a third
// of the decoder. The tangents and normals are computed first, kChunk samples at a time, in
// arrays a lane each, by loops the compiler vectorises (SSE2 doubles and floats: the same
// IEEE operations in the same order as predict_tangent and derive_normal, contraction off,
// so the same bits; tile_codec_test compares every decoded sample).
void assemble_lossless(const std::string (&plain)[16], const std::vector<uint32_t>& slope_bits,
                       const std::vector<uint32_t>& residual_bits,
                       const std::vector<CameraTerms>& terms, size_t n, Hypersurfel* s) {
  const std::string &position = plain[0], &time = plain[1], &colour = plain[5], &flags = plain[6],
                    &camera = plain[7], &label = plain[8], &selection = plain[9],
                    &object = plain[10], &id = plain[11];
  constexpr size_t kChunk = 128;
  // A chunk's samples, lane-major: offset from the camera, depth, the camera's a_u and a_v
  // (zero, with the offset, where nothing is predicted), then the tangents' bits and the
  // normals.
  double xc[3][kChunk], depth[kChunk], axis[2][3][kChunk];
  uint32_t predicted[kChunk], tangent[2][3][kChunk];  // predicted: all ones or zero
  float sign[kChunk], pred[3][kChunk], normal[3][kChunk];
  uint64_t prev_id = 0;
  size_t hint = 0;
  for (size_t c0 = 0; c0 < n; c0 += kChunk) {
    const size_t m = std::min(kChunk, n - c0);
    for (size_t j = 0; j < m; ++j) {  // sample_ray, a sample at a time (its camera's terms)
      const size_t i = c0 + j;
      const CameraTerms* ct = find_terms(terms, load<uint16_t>(camera, i), &hint);
      double d = 1;
      for (int k = 0; k < 3; ++k)
        xc[k][j] = ct ? double{load<float>(position, k * n + i)} - ct->c[k] : 0.0;
      if (ct) d = ct->z[0] * xc[0][j] + ct->z[1] * xc[1][j] + ct->z[2] * xc[2][j];
      const bool ok = ct && std::abs(d) > 0 && std::isfinite(d);
      predicted[j] = ok ? ~0u : 0u;
      depth[j] = ok ? d : 1.0;
      for (int w = 0; w < 2; ++w) {
        for (int k = 0; k < 3; ++k) axis[w][k][j] = ok ? ct->a[w][k] : 0.0;
      }
      sign[j] = (static_cast<uint8_t>(flags[i]) & kFlagNormalFlip) ? -1.0f : 1.0f;
    }
    for (int w = 0; w < 2; ++w) {  // predict_tangent, then the residual
      const uint32_t* slope = slope_bits.data() + w * n + c0;
      for (size_t j = 0; j < m; ++j) {
        const double g = bits_float(slope[j]);
        const double q = g / depth[j], r = g + depth[j];
        for (int k = 0; k < 3; ++k)
          pred[k][j] = static_cast<float>(q * xc[k][j] + r * axis[w][k][j]);
      }
      for (int k = 0; k < 3; ++k) {
        const uint32_t* res = residual_bits.data() + (3 * w + k) * n + c0;
        for (size_t j = 0; j < m;
             ++j) {  // no prediction (0.0f) without a camera term or a finite slope
          const uint32_t finite =
              0u - static_cast<uint32_t>((slope[j] & 0x7f800000u) != 0x7f800000u);
          tangent[w][k][j] = (float_bits(pred[k][j]) & predicted[j] & finite) + unzigzag32(res[j]);
        }
      }
    }
    for (size_t j = 0; j < m; ++j) {  // derive_normal
      const float a0 = bits_float(tangent[0][0][j]), a1 = bits_float(tangent[0][1][j]),
                  a2 = bits_float(tangent[0][2][j]);
      const float b0 = bits_float(tangent[1][0][j]), b1 = bits_float(tangent[1][1][j]),
                  b2 = bits_float(tangent[1][2][j]);
      const float n0 = a1 * b2 - a2 * b1, n1 = a2 * b0 - a0 * b2, n2 = a0 * b1 - a1 * b0;
      const float len = __builtin_sqrtf(n0 * n0 + n1 * n1 + n2 * n2);
      const float f = len > 0 ? sign[j] / len : 0.0f;
      normal[0][j] = n0 * f, normal[1][j] = n1 * f, normal[2][j] = n2 * f;
    }
    for (size_t j = 0; j < m; ++j) {
      const size_t i = c0 + j;
      Hypersurfel h;
      for (int a = 0; a < 3; ++a) h.position[a] = load<float>(position, a * n + i);
      h.t = load<float>(time, i);
      for (int k = 0; k < 3; ++k) {
        h.t1[k] = bits_float(tangent[0][k][j]), h.t2[k] = bits_float(tangent[1][k][j]),
        h.normal[k] = normal[k][j];
        h.colour[k] = static_cast<uint8_t>(colour[k * n + i]);
      }
      h.flags = static_cast<uint8_t>(flags[i]);
      h.camera = load<uint16_t>(camera, i);
      h.reserved = 0;
      h.label = load<uint32_t>(label, i);
      h.selection = load<uint32_t>(selection, i);
      h.object = load<uint32_t>(object, i);
      prev_id += unzigzag64(load<uint64_t>(id, i));
      h.id = prev_id;
      s[i] = h;
    }
  }
}

// The decoder's buffers, one set a thread, so that a block reuses the memory of the last
// instead of allocating it and zero-filling it (std::string::resize and vector::resize
// fill what they add; a warm buffer is only refilled past the largest size it held). The
// field columns get a buffer each, as their sizes differ. Released after a block that
// leaves more than kMaxBytes held.
struct DecodeScratch {
  static constexpr size_t kMaxBytes = size_t{16} << 20;
  std::vector<CameraTerms> terms;
  std::string slopes, residuals, ray, plain, field[16], plains[16];
  std::vector<uint32_t> slope_bits, residual_bits, ray_words, values;
  std::vector<uint16_t> tilt_codes;

  size_t bytes() const {
    size_t b = terms.capacity() * sizeof(CameraTerms) + slopes.capacity() + residuals.capacity() +
               ray.capacity() + plain.capacity() + tilt_codes.capacity() * 2 +
               (slope_bits.capacity() + residual_bits.capacity() + ray_words.capacity() +
                values.capacity()) *
                   4;
    for (int i = 0; i < 16; ++i) b += field[i].capacity() + plains[i].capacity();
    return b;
  }
};

DecodeScratch& decode_scratch() {
  thread_local DecodeScratch scratch;
  return scratch;
}

}  // namespace

Status decode_tile_block(std::string_view bytes, const Grid& grid, const TileKey& expected_key,
                         const std::string& where, std::vector<Hypersurfel>* out) {
  // Whatever the decoder found wrong, `out` is left as it came (the samples of a block
  // found damaged half way are dropped).
  const size_t base = out->size();
  auto bad = [&](const std::string& why) {
    out->resize(base);
    return Status::corruption(where + ": " + why);
  };
  constexpr size_t kHeader = 4 + 2 + 1 + 1 + 16 + 4;
  if (bytes.size() < kHeader + 4) return bad("tile block too short");
  const uint32_t stored_crc = decode_fixed32(bytes.data() + bytes.size() - 4);
  const uint32_t crc = crc32_of(bytes.data(), bytes.size() - 4);
  if (crc != stored_crc) return bad("tile block checksum mismatch");
  const char* p = bytes.data();
  if (decode_fixed32(p) != kBlockMagic) return bad("bad tile block magic");
  const uint16_t version = decode_fixed16(p + 4);
  if (version < 1 || version > kBlockVersion) return bad("unsupported tile block version");
  const auto codec = static_cast<TileCodec>(static_cast<uint8_t>(p[6]));
  if (codec != TileCodec::kZstd && codec != TileCodec::kZstdQ16 && codec != TileCodec::kZstdLossy) {
    return bad("unknown codec");
  }
  const bool lossy = codec == TileCodec::kZstdLossy;
  if (lossy && version < 3) return bad("the lossy codec in a block before version 3");
  const size_t ncol = static_cast<uint8_t>(p[7]);
  TileKey key{
      static_cast<int32_t>(decode_fixed32(p + 8)), static_cast<int32_t>(decode_fixed32(p + 12)),
      static_cast<int32_t>(decode_fixed32(p + 16)), static_cast<int32_t>(decode_fixed32(p + 20))};
  if (key != expected_key) {
    return bad("tile block holds " + key.to_string() + ", manifest says " +
               expected_key.to_string());
  }
  const size_t n = decode_fixed32(p + 24);
  const Column* columns = lossy ? kColumnsLossy : version >= 3 ? kColumnsV3 : kColumnsV2;
  const size_t want_ncol = lossy          ? kNumColumnsLossy
                           : version >= 3 ? kNumColumnsV3
                           : version == 2 ? kNumColumnsV2
                                          : kNumColumnsV1;
  const size_t terms_bytes = lossy ? kLossyCameraTermsBytes : kCameraTermsBytes;
  if (ncol != want_ncol) return bad("unexpected column count");
  if (bytes.size() < kHeader + ncol * 12 + 4) return bad("tile block directory truncated");
  // The directory is checked whole before anything is allocated, so a damaged count
  // cannot ask for more memory than its payloads could hold: zstd expands at most
  // kMaxZstdRatio to 1 (a 4-byte RLE block gives 128 KiB), and each frame states its size.
  constexpr uint64_t kMaxZstdRatio = 32768;
  size_t at = kHeader + ncol * 12;
  for (size_t ci = 0; ci < ncol; ++ci) {
    const char* d = p + kHeader + ci * 12;
    const Column& c = columns[ci];
    if (static_cast<uint8_t>(d[0]) != c.id) return bad("unexpected column id");
    const uint64_t raw_size = decode_fixed32(d + 4), comp_size = decode_fixed32(d + 8);
    if (c.kind == Kind::kBasis) {
      if (raw_size % terms_bytes != 0 || raw_size > terms_bytes * 65536) {
        return bad("camera terms column has a bad size");
      }
    } else if (c.kind == Kind::kResiduals &&
               version >= 4) {  // a layout byte, then at most 25n bytes
      if (raw_size < uint64_t{n} + 1 || raw_size > uint64_t{n} * 25 + 1) {
        return bad("residual column size does not match surfel count");
      }
    } else {
      const uint64_t want =
          (c.id == 0 && codec != TileCodec::kZstd) ? uint64_t{n} * 6 : uint64_t{n} * c.size;
      if (raw_size != want) return bad("column size does not match surfel count");
    }
    if (at + comp_size > bytes.size() - 4) return bad("column payload truncated");
    if (raw_size > comp_size * kMaxZstdRatio ||
        ZSTD_getFrameContentSize(p + at, comp_size) != static_cast<unsigned long long>(raw_size)) {
      return bad("column payload cannot hold " + std::to_string(n) + " surfels");
    }
    at += comp_size;
  }
  if (at != bytes.size() - 4) return bad("trailing bytes in tile block");
  out->resize(base + n);  // value-initialised: zero, what no column sets (reserved)
  Hypersurfel* s = out->data() + base;
  DecodeScratch& scratch = decode_scratch();
  const ReleaseIfLarge<DecodeScratch> release(scratch);
  std::vector<CameraTerms>& terms = scratch.terms;
  terms.clear();
  std::string& plain = scratch.plain;
  std::string_view slopes, residuals, ray;  // those columns, decompressed (in the scratch)
  // The default codec's samples are assembled whole from unshuffled columns (plains, by
  // column id); the others store each column into the samples as it comes.
  const bool sample_major = version >= 3 && codec == TileCodec::kZstd;
  std::string(&plains)[16] = scratch.plains;
  // The columns, their sizes as the directory (checked above) states them.
  size_t pos = kHeader + ncol * 12;
  for (size_t ci = 0; ci < ncol; ++ci) {
    const char* d = p + kHeader + ci * 12;
    const Column& c = columns[ci];
    const size_t raw_size = decode_fixed32(d + 4);
    const size_t comp_size = decode_fixed32(d + 8);
    std::string& raw = c.kind == Kind::kSlopes      ? scratch.slopes
                       : c.kind == Kind::kResiduals ? scratch.residuals
                       : c.kind == Kind::kRay       ? scratch.ray
                                                    : scratch.field[c.id];
    grow_to(&raw, raw_size);
    size_t z = ZSTD_decompressDCtx(decompress_context(), raw.data(), raw_size, p + pos, comp_size);
    if (ZSTD_isError(z) || z != raw_size) return bad("column does not decompress");
    const std::string_view column(raw.data(), raw_size);
    if (c.kind == Kind::kSlopes) slopes = column;
    if (c.kind == Kind::kResiduals) residuals = column;
    if (c.kind == Kind::kRay) ray = column;
    if (c.id == 0 && codec != TileCodec::kZstd) {
      scatter_q16(column, n, grid, key, s);
    } else if (c.kind == Kind::kBasis) {
      for (size_t e = 0; e < raw_size; e += terms_bytes) {
        CameraTerms ct;
        ct.camera = decode_fixed16(raw.data() + e);
        if (!terms.empty() && ct.camera <= terms.back().camera)
          return bad("camera terms out of order");
        const char* v = raw.data() + e + 2;
        for (double* dst : {ct.c, ct.z, ct.a[0], ct.a[1]}) {
          for (int k = 0; k < 3; ++k, v += 8) dst[k] = same_bits<double>(decode_fixed64(v));
        }
        if (lossy) {
          for (int k = 0; k < 3; ++k, v += 8) ct.r0[k] = same_bits<double>(decode_fixed64(v));
        }
        ct.set_norms();
        terms.push_back(ct);
      }
    } else if (sample_major && (c.kind == Kind::kField || c.kind == Kind::kDelta)) {
      unshuffle_column(column, c.width, &plains[c.id]);
    } else if (c.kind == Kind::kField || c.kind == Kind::kDelta) {
      scatter_shuffled(column, n, c, &plain, s);
      if (c.kind == Kind::kDelta) delta_decode(s, n);
    }
    pos += comp_size;
  }
  if (lossy) {  // positions on their camera's rays, tangents from tilt angles (see lossy_columns)
    const double depth_step = grid.cell_size / kDepthSteps;
    int32_t prev[3] = {0, 0, 0};
    size_t hint = 0;
    std::vector<uint32_t>&ray_words = scratch.ray_words, &residual_bits = scratch.residual_bits;
    std::vector<uint16_t>& tilt_codes = scratch.tilt_codes;
    unshuffle32(ray, 4 * n, &ray_words);
    if (!residual_lanes(version, residuals, n, &residual_bits, &scratch.values))
      return bad("residual column is damaged (its layout, size or lane masks)");
    unshuffle16(slopes, 2 * n, &tilt_codes);
    for (size_t i = 0; i < n; ++i) {
      Hypersurfel& h = s[i];
      const CameraTerms* ct = find_terms(terms, h.camera, &hint);
      const uint32_t mode = ray_words[i];
      if (mode > 1 || (mode == 1 && !ct)) return bad("bad ray code of sample " + std::to_string(i));
      if (mode == 1) {
        for (int k = 0; k < 3; ++k) {
          prev[k] = static_cast<int32_t>(static_cast<uint32_t>(prev[k]) +
                                         unzigzag32(ray_words[(k + 1) * n + i]));
        }
        ray_position(*ct, depth_step, prev, h.position);
      }
      const SampleRay sr = sample_ray(ct, h.position);
      for (int which = 0; which < 2; ++which) {
        float* t = which == 0 ? h.t1 : h.t2;
        const double step = ct ? pixel_step(*ct, h.position, which) : 0.0;
        const auto q = static_cast<int16_t>(tilt_codes[which * n + i]);
        if (std::abs(q) >= kAngleSteps) return bad("bad tilt code of sample " + std::to_string(i));
        float pred[3];
        predict_tangent(sr, which, angle_slope(q, step), pred);
        for (int k = 0; k < 3; ++k)
          t[k] =
              bits_float(float_bits(pred[k]) + unzigzag32(residual_bits[(3 * which + k) * n + i]));
      }
      derive_normal(&h);  // not stored: see hypersurfel.h
    }
  } else if (version >= 3) {  // tangents: prediction from position and camera, plus the residual
    size_t hint = 0;
    std::vector<uint32_t>&slope_bits = scratch.slope_bits, &residual_bits = scratch.residual_bits;
    unshuffle32(slopes, 2 * n, &slope_bits);
    if (!residual_lanes(version, residuals, n, &residual_bits, &scratch.values))
      return bad("residual column is damaged (its layout, size or lane masks)");
    if (sample_major) {
      assemble_lossless(plains, slope_bits, residual_bits, terms, n, s);
      return Status::ok();
    }
    for (size_t i = 0; i < n; ++i) {
      Hypersurfel& h = s[i];
      lossless_tangents(sample_ray(find_terms(terms, h.camera, &hint), h.position), slope_bits,
                        residual_bits, n, i, &h);
    }
  } else {
    for (size_t i = 0; i < n; ++i) derive_normal(&s[i]);
  }
  if (version == 1) {
    for (size_t i = 0; i < n; ++i) s[i].id = legacy_sample_id(s[i]);
  }
  return Status::ok();
}

}  // namespace hv
