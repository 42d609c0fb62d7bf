#include "render/splat.h"

#include <oneapi/tbb/enumerable_thread_specific.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>

#include <Eigen/Core>
#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>

#include "render/src/float4.h"

namespace hv {
namespace {

// A splat after projection: screen centre, inverse screen covariance (conic), depth.
struct Projected {
  float u, v;     // pixel coordinates (column, row from the top)
  float a, b, c;  // conic: r^2 = a du^2 + 2 b du dv + c dv^2
  float inv_a;    // 1 / a
  float z;
  int x0, y0, x1, y1;  // pixel bounding box of the cutoff ellipse, inclusive
  uint16_t core[4];    // the same of the core (r <= 1): x0, y0, x1, y1 (ViewTerms::core_boxes)
  float view_a;        // angle at the sample between its capture camera and the view, degrees
                       // (-1: not weighted by view)
  float view_b;        // (view_a + kViewEpsDeg)^-view_power
  float rgb[3];        // linear colour
  float alpha;         // boundary_alpha for kFlagBoundary samples, else 1
  uint32_t label;
  uint16_t camera;
  bool measured_here;  // object 0: not moved since its camera saw it
  bool evidence;       // outside the drawn selection: free-space evidence alone
};

constexpr double kViewEpsDeg = 0.1;  // keeps the weights finite at a capture camera's own view

// ceil and floor of a float or double well inside int's range, by conversion (SSE2 has
// no rounding instruction; std::ceil would be a libm call).
template <class T>
inline int ceil_to_int(T x) {
  const int i = static_cast<int>(x);
  return i + (static_cast<T>(i) < x);
}
template <class T>
inline int floor_to_int(T x) {
  const int i = static_cast<int>(x);
  return i - (static_cast<T>(i) > x);
}

// x^p for x > 0, by products where |p| is a whole number up to 8 (the default 2): the
// view weights take one a splat and one a pixel (std::pow was 3 % of a render job).
double view_pow(double x, double p) {
  const int n = static_cast<int>(std::abs(p));
  if (n != std::abs(p) || n > 8) return std::pow(x, p);
  double r = 1;
  for (int k = 0; k < n; ++k) r *= x;
  return p < 0 ? 1 / r : r;
}

// What project() needs of the view besides the camera, computed once a render.
struct ViewTerms {
  Eigen::Vector3d centre;  // the view's centre, cam.centre()
  double max_lambda;       // (max_radius_px / cutoff)^2: the largest eigenvalue of S unclamped
  const float* linear;     // srgb_to_linear_table()
  // By object id, beside object_to_capture where depth_error is given: the inverse of its
  // linear part, which takes a capture ray back to the object's place.
  std::vector<Eigen::Matrix3d> capture_to_object;
  bool core_boxes;  // the image fits Projected::core's 16 bits (else the cutoff's box serves)
};

bool project(const SliceSample& s, const Camera& cam, const SplatOptions& o, const ViewTerms& vt,
             Projected* p) {
  p->evidence = !o.draws(s);  // set first: the counts below read it for culled samples too
  const Eigen::Vector3d x(s.position[0], s.position[1], s.position[2]);
  const Eigen::Vector3d q = cam.R * x + cam.t;
  if (q.z() <= 1e-6) return false;
  const double fx = cam.K(0, 0), sk = cam.K(0, 1), fy = cam.K(1, 1);
  const double iz = 1.0 / q.z();
  const double u = cam.K(0, 0) * q.x() * iz + sk * q.y() * iz + cam.K(0, 2);
  double v = fy * q.y() * iz + cam.K(1, 2);
  // Jacobian of (u, v) with respect to the world point: J_cam R.
  Eigen::Matrix<double, 2, 3> jc;
  jc << fx * iz, sk * iz, -(fx * q.x() + sk * q.y()) * iz * iz, 0, fy * iz, -fy * q.y() * iz * iz;
  if (cam.bottom_left_origin) {  // rows count from the top in the image
    v = cam.height - 1 - v;
    jc.row(1) *= -1;
  }
  const Eigen::Matrix<double, 2, 3> J = jc * cam.R;
  Eigen::Matrix3d V;
  V << s.cov[0], s.cov[1], s.cov[2], s.cov[1], s.cov[3], s.cov[4], s.cov[2], s.cov[4], s.cov[5];
  Eigen::Matrix2d S = o.splat_scale * o.splat_scale * (J * V * J.transpose());
  // Where the sample was captured, for the view weighting and the depth error: its place,
  // or a moved object's taken back through object_to_capture (`back`; all zeros: pasted
  // from another store, seen by none of its capture cameras).
  const Eigen::Matrix4d* back = s.object > 0 && s.object < o.object_to_capture.size()
                                    ? &o.object_to_capture[s.object]
                                    : nullptr;
  const bool captured = s.camera < o.camera_centres.size() && (!back || (*back)(3, 3) != 0);
  const Eigen::Vector3d at =
      captured && back
          ? Eigen::Vector3d(back->topLeftCorner<3, 3>() * x + back->topRightCorner<3, 1>())
          : x;
  // The capture camera's depth error e: the point lies along r = x - c with std-dev e |r|,
  // which adds e^2 (J r)(J r)^T to its screen covariance (the footprint of Eq. 7 widened
  // by the position's uncertainty; J r = 0 at the capture camera's own view). A moved
  // object's ray is the one it was captured along, moved here.
  if (captured && s.camera < o.depth_error.size() && o.depth_error[s.camera] > 0) {
    const Eigen::Vector3d ray = at - o.camera_centres[s.camera];
    const Eigen::Vector2d g =
        J * (back ? Eigen::Vector3d(vt.capture_to_object[s.object] * ray) : ray);
    S += (o.depth_error[s.camera] * o.depth_error[s.camera]) * (g * g.transpose());
  }
  S(0, 0) += o.lowpass;
  S(1, 1) += o.lowpass;
  // Clamp huge footprints (samples grazing the camera) to max_radius. The larger
  // eigenvalue is at most the trace, so below the limit it need not be found.
  const double tr = S.trace();
  if (tr > vt.max_lambda) {
    const double lmax = 0.5 * tr + std::sqrt(std::max(0.0, 0.25 * tr * tr - S.determinant()));
    if (lmax > vt.max_lambda) S *= vt.max_lambda / lmax;
  }
  const double d = S.determinant();
  if (!(d > 0)) return false;
  // The ellipse r^2 <= cutoff^2 spans cutoff sqrt(S_xx) columns and cutoff sqrt(S_yy)
  // rows either side of its centre (a hundredth of a pixel more, for rounding).
  const double sx = std::sqrt(S(0, 0)), sy = std::sqrt(S(1, 1)), inv_d = 1.0 / d;
  const double rx = o.cutoff * sx + 0.01, ry = o.cutoff * sy + 0.01;
  p->u = static_cast<float>(u);
  p->v = static_cast<float>(v);
  p->a = static_cast<float>(S(1, 1) * inv_d);
  p->b = static_cast<float>(-S(0, 1) * inv_d);
  p->c = static_cast<float>(S(0, 0) * inv_d);
  p->inv_a = 1.0f / p->a;
  p->z = static_cast<float>(q.z());
  // Clamped to just outside the image before rounding, so a splat far off screen (u, v
  // beyond int's range near the camera plane) gets an empty box, not an overflow.
  if (!std::isfinite(u) || !std::isfinite(v)) return false;
  auto box = [](double x, int n) { return std::clamp(x, -1.0, static_cast<double>(n)); };
  p->x0 = std::max(0, ceil_to_int(box(u - rx, cam.width)));
  p->x1 = std::min(cam.width - 1, floor_to_int(box(u + rx, cam.width)));
  p->y0 = std::max(0, ceil_to_int(box(v - ry, cam.height)));
  p->y1 = std::min(cam.height - 1, floor_to_int(box(v + ry, cam.height)));
  if (vt.core_boxes) {  // the core's: surface_radius sqrt(S_xx) by sqrt(S_yy), a hundredth more
    const double cx = o.surface_radius * sx + 0.01, cy = o.surface_radius * sy + 0.01;
    p->core[0] = static_cast<uint16_t>(std::max(0, ceil_to_int(box(u - cx, cam.width))));
    p->core[1] = static_cast<uint16_t>(std::max(0, ceil_to_int(box(v - cy, cam.height))));
    p->core[2] =
        static_cast<uint16_t>(std::min(cam.width - 1, floor_to_int(box(u + cx, cam.width))));
    p->core[3] =
        static_cast<uint16_t>(std::min(cam.height - 1, floor_to_int(box(v + cy, cam.height))));
  }
  for (int k = 0; k < 3; ++k) p->rgb[k] = vt.linear[s.colour[k]];
  p->alpha = (s.flags & kFlagBoundary) ? static_cast<float>(o.boundary_alpha) : 1.0f;
  p->label = s.label;
  p->camera = s.camera;
  p->measured_here = s.object == 0;
  p->view_a = -1.0f;
  if (captured) {  // the angle where it was captured
    const Eigen::Vector3d to_view =
        back ? Eigen::Vector3d(back->topLeftCorner<3, 3>() * (vt.centre - x))
             : Eigen::Vector3d(vt.centre - x);
    const Eigen::Vector3d to_capture = o.camera_centres[s.camera] - at;
    const double len2 = to_view.squaredNorm() * to_capture.squaredNorm();
    const double cos_a = len2 > 0 ? to_view.dot(to_capture) / std::sqrt(len2) : 1.0;
    const double a = std::acos(std::clamp(cos_a, -1.0, 1.0)) * 180.0 / M_PI;
    p->view_a = static_cast<float>(a);
    p->view_b = static_cast<float>(view_pow(a + kViewEpsDeg, -o.view_power));
  }
  // Evidence serves the free-space rule only, which needs its view angle and its
  // measurement where it was captured.
  if (p->evidence && (p->view_a < 0 || !p->measured_here)) return false;
  return p->x0 <= p->x1 && p->y0 <= p->y1;
}

// A tile's front or back layer: for each group of four neighbouring pixels of a row
// (pixels in rows of `stride`, a multiple of 4), its sums side by side, so adding a
// splat's fragments to a group touches 160 contiguous bytes instead of ten arrays.
struct Sums {
  float4 r, g, b;
  float4 w, wc, wa, wz, wk;  // geometric, colour and alpha (view-weighted), depth, colour
  float4 best_w;
  int4 id;
};
struct Layers {
  std::vector<Sums> s;
  bool used = false;  // s holds this tile's sums (else every sum is zero)
  // Readies the layer for a tile of n_px pixels; zeroes it now, or at its first add4
  // (the back layer: most tiles have no fragment behind their visible surface).
  void reset(size_t n_px, bool now) {
    used = false;
    s.resize(n_px / 4);
    if (now) zero();
  }
  void zero() {
    std::fill(s.begin(), s.end(), Sums{});
    used = true;
  }
  const Sums& at(size_t px) const {
    static const Sums none{};
    return used ? s[px / 4] : none;
  }
  // Adds four pixels' fragments of one splat (w: geometric weight, 0 where none; cw: w
  // times the view weight; kw: the colour weight, w^colour_power times the view weight),
  // each sum in splat order.
  void add4(size_t px, float4 w4, float4 cw4, float4 kw4, const Projected& p) {
    if (!used) zero();
    Sums& q = s[px / 4];
    q.r += kw4 * p.rgb[0];
    q.g += kw4 * p.rgb[1];
    q.b += kw4 * p.rgb[2];
    q.wk += kw4;
    q.wc += cw4;
    q.w += w4;
    q.wa += cw4 * p.alpha;
    q.wz += w4 * p.z;
    const int4 better = w4 > q.best_w;
    q.best_w = select4(better, w4, q.best_w);
    q.id = (better & static_cast<int32_t>(p.label)) | (q.id & ~better);
  }
};

}  // namespace

// One screen tile's per-pixel working arrays, kept by each thread from tile to tile
// (fresh ones a tile cost a page fault a 4 KiB of them).
struct TileBuffers {
  std::vector<float> zmin, zany, amin, zcarve, zcarve_lo, zfront, back_a, back_z;
  std::vector<uint32_t> front_lo, front_hi, back_cam;
  Layers front, back;
};

struct SplatScratch::Buffers {
  tbb::enumerable_thread_specific<TileBuffers> tiles;
  std::vector<Projected> proj;
  std::vector<uint8_t> ok;
  std::vector<uint32_t> at;      // per chunk and tile: count, then start
  std::vector<uint32_t> binned;  // splat indices, tile after tile
};

SplatScratch::SplatScratch() : b_(std::make_unique<Buffers>()) {}
SplatScratch::~SplatScratch() = default;
SplatScratch::SplatScratch(SplatScratch&&) noexcept = default;
SplatScratch& SplatScratch::operator=(SplatScratch&&) noexcept = default;

// With the eighth of room size_for() leaves.
size_t splat_bytes_per_sample() {
  return (sizeof(Projected) + 1 /* ok */ + 2 * sizeof(uint32_t) /* bins */) * 9 / 8;
}

namespace {

// Sizes a scratch array for `n` entries that are all written anew. One that must grow is
// freed first and made with an eighth of room to spare, so a frame a little fuller than
// the one before neither copies the old array nor holds it beside the new one (which
// took a render job's peak 20 % over --mem: docs/PERFORMANCE.md, "Memory").
template <class T>
void size_for(std::vector<T>* v, size_t n) {
  if (v->capacity() < n) {
    std::vector<T>().swap(*v);
    v->reserve(n + n / 8);
  }
  v->resize(n);
}

}  // namespace

namespace {

// What every screen tile of a frame reads: the projected splats binned by tile, the view
// and the options (splat_render's phases 1 and 2 make them).
struct FrameTiles {
  const Camera& cam;
  const SplatOptions& o;
  const std::vector<Projected>& proj;
  const std::vector<uint32_t>& binned;
  const std::vector<size_t>& tile_begin;
  int tpx, tiles_x;
  int stride;  // a tile's pixel rows in its arrays
  bool core_boxes;
  float core2, cut2;
  Eigen::Matrix3d kinv;                          // the view's inverse intrinsics
  std::vector<Eigen::Vector3d> centres_in_view;  // the capture cameras', for the free-space rule
};

// Phase 3 of splat_render for one screen tile, in its four passes over the tile's buffers:
// the depth of the visible surface, the view weights and the free-space rule, the
// accumulation into front and back layers, and the resolve of front over back.
class TileRender {
 public:
  TileRender(const FrameTiles& f, size_t t, TileBuffers* tb)
      : f_(f),
        cam(f.cam),
        o(f.o),
        proj(f.proj),
        stride(f.stride),
        core_boxes(f.core_boxes),
        core2(f.core2),
        cut2(f.cut2),
        t_(t),
        tb(*tb),
        zmin(tb->zmin),
        zany(tb->zany),
        amin(tb->amin),
        zcarve(tb->zcarve),
        zcarve_lo(tb->zcarve_lo) {
    const int tx = static_cast<int>(t % f.tiles_x), ty = static_cast<int>(t / f.tiles_x);
    x0 = tx * f.tpx;
    y0 = ty * f.tpx;
    x1 = std::min(cam.width, x0 + f.tpx);
    y1 = std::min(cam.height, y0 + f.tpx);
    n_px = static_cast<size_t>(stride) * (y1 - y0);
  }
  // The splats binned to this tile, in input order.
  struct Bin {
    const uint32_t* b;
    const uint32_t* e;
    const uint32_t* begin() const { return b; }
    const uint32_t* end() const { return e; }
  };
  Bin bin() const {
    return Bin{f_.binned.data() + f_.tile_begin[t_], f_.binned.data() + f_.tile_begin[t_ + 1]};
  }

  // zmin: the nearest core per pixel; zany (keep_nearest_depth): the nearest of any splat.
  void depth_pass() {
    // The members a pass uses, as locals: the passes read as they did before they were methods.
    const std::vector<Projected>& proj = this->proj;
    std::vector<float>&zmin = this->zmin, &zany = this->zany;
    const size_t n_px = this->n_px;
    zmin.assign(n_px, kInf);
    zany.assign(o.keep_nearest_depth ? n_px : 0, kInf);
    for (uint32_t i : bin()) {
      const Projected& p = proj[i];
      if (p.evidence) continue;
      visit4(p, true, [&](size_t px, float4, int4 in) { min_into(&zmin[px], in, p.z); });
      if (!zany.empty())
        visit4(p, false, [&](size_t px, float4, int4 in) { min_into(&zany[px], in, p.z); });
    }
  }

  // a_min per pixel, and the free-space rule (view-weighted renders only).
  void view_pass() {
    // The members a pass uses, as locals: the passes read as they did before they were methods.
    const std::vector<Projected>& proj = this->proj;
    std::vector<float>&zmin = this->zmin, &amin = this->amin, &zcarve = this->zcarve,
    &zcarve_lo = this->zcarve_lo;
    const bool weighted = this->weighted;
    const float tol = this->tol;
    const int x0 = this->x0, y0 = this->y0, x1 = this->x1, y1 = this->y1, stride = this->stride;
    const size_t n_px = this->n_px;
    // View weighting: per pixel, the smallest view angle a_min among the splats whose
    // core forms the visible surface; a sample's colour weight is
    // ((a_min + e) / (a + e))^view_power, so the camera nearest the view dominates
    // wherever it sees the surface, reproduces its own view, and cameras blend
    // smoothly where they see it about equally well (unstructured lumigraph rendering [4]).
    amin.assign(weighted ? n_px : 0, kInf);
    zcarve.assign(weighted ? n_px : 0, 0.0f);
    zcarve_lo.clear();
    if (weighted) {
      // Per pixel: the cameras whose cores form the front surface, and behind it the
      // core of the best-placed camera (smallest view angle) with its depth.
      // The cameras as two 32-bit masks, lo (0-31) and hi (32-63), so four pixels are one int4.
      std::vector<uint32_t>&front_lo = tb.front_lo, &front_hi = tb.front_hi,
      &back_cam = tb.back_cam;
      std::vector<float>&back_a = tb.back_a, &back_z = tb.back_z;
      front_lo.assign(n_px, 0);
      front_hi.assign(n_px, 0);
      back_cam.assign(n_px, 0);
      back_a.assign(n_px, kInf);
      back_z.assign(n_px, 0.0f);
      for (uint32_t i : bin()) {
        const Projected& p = proj[i];
        if (p.view_a < 0) continue;
        const int32_t bit =
            p.camera < 64 ? static_cast<int32_t>(uint32_t{1} << (p.camera & 31)) : 0;
        std::vector<uint32_t>& front_cams = p.camera < 32 ? front_lo : front_hi;
        visit4(p, true, [&](size_t px, float4, int4 in) {
          const float4 zm = load4(&zmin[px]);
          const int4 front = in & (p.z <= zm * tol);
          // Evidence never forms the front, but on the drawn surface (within
          // depth_tolerance of it either way) it is weighted as a part of it: a camera
          // nearer the view that saw that surface unselected there makes the others'
          // selected samples as faint as in the whole frame. Nearer, it occludes, which a
          // cutout ignores.
          const int4 on = p.evidence ? front & (p.z * tol >= zm) : front;
          store4(&amin[px],
                 select4(on, min4(load4(&amin[px]), splat4(p.view_a)), load4(&amin[px])));
          store4(&front_cams[px], load4(&front_cams[px]) | (on & bit));
          if (!p.measured_here) return;
          const float4 ba = load4(&back_a[px]);
          // Where no drawn core lies (a cutout's evidence alone), evidence is a candidate too.
          const int4 back = in & ~(front & (zm < splat4(kInf))) & (p.view_a < ba);
          store4(&back_a[px], select4(back, splat4(p.view_a), ba));
          store4(&back_z[px], select4(back, splat4(p.z), load4(&back_z[px])));
          store4(&back_cam[px],
                 (back & static_cast<int32_t>(p.camera)) | (load4(&back_cam[px]) & ~back));
        });
      }
      // A camera that saw the far surface along a line of sight passing within a
      // pixel of the front surface's place, and saw nothing there itself, measured that
      // place as empty: the front surface there is a footprint overshooting a
      // silhouette (or a flying pixel), and the far surface is the visible one. At an
      // input camera's own view its lines of sight are the view's rays, so its own
      // measurements decide every pixel it saw.
      for (int y = y0; y < y1; ++y) {
        for (int x = x0; x < x1; ++x) {
          const size_t lp = static_cast<size_t>(y - y0) * stride + (x - x0);
          if (!std::isfinite(back_a[lp])) continue;
          const uint32_t c = back_cam[lp];
          const bool cored = std::isfinite(zmin[lp]);
          // It saw the front too (a real edge); past 64 cameras that is not tracked: keep.
          if (cored && (c >= 64 || (((c < 32 ? front_lo[lp] : front_hi[lp]) >> (c & 31)) & 1)))
            continue;
          const double row = cam.bottom_left_origin ? cam.height - 1 - y : y;
          const Eigen::Vector3d ray = f_.kinv * Eigen::Vector3d(x, row, 1.0);  // z = 1
          const double zb = back_z[lp];
          const Eigen::Vector3d& a = f_.centres_in_view[c];
          if (!(zb - a.z() > 1e-9)) continue;
          if (cored) {
            const double zf = zmin[lp];
            if (zf <= a.z()) continue;
            const double sight =
                (zf - a.z()) / (zb - a.z());  // along a -> far point, at the front's depth
            const Eigen::Vector3d at = a + sight * (ray * zb - a);
            const double off_px = cam.K(0, 0) * (at - ray * zf).head<2>().norm() / zf;
            if (off_px > 1.0) continue;
          } else {
            // No drawn core here, only a cutout's evidence: the drawn splats' outer
            // footprints reaching this pixel lie where camera c saw through to the
            // evidence. Its line of sight stays within a pixel of this pixel's ray from
            // the evidence's depth zb in to z_lo = zb fx g / (1 + fx g), with g its
            // offset from the ray per unit of depth; splats in [z_lo, zb / tol) are
            // dropped (at c's own view g = 0: every one nearer).
            const double fg =
                cam.K(0, 0) * (a.head<2>() - a.z() * ray.head<2>()).norm() / (zb - a.z());
            const float z_lo = static_cast<float>(std::max(zb * fg / (1 + fg), a.z()));
            if (!(z_lo < zb / tol)) continue;
            if (zcarve_lo.empty()) zcarve_lo.assign(n_px, 0.0f);
            zcarve_lo[lp] = z_lo;
          }
          zcarve[lp] = static_cast<float>(zb / tol);
          zmin[lp] = static_cast<float>(zb);  // the far surface is the visible one
          amin[lp] = back_a[lp];
        }
      }
      // a_min as (a_min + e)^view_power; +inf where no core formed the surface (no weighting).
      for (float& a : amin)
        a = std::isfinite(a) ? static_cast<float>(view_pow(a + kViewEpsDeg, o.view_power)) : a;
    }
  }

  void accumulate() {
    // The members a pass uses, as locals: the passes read as they did before they were methods.
    const std::vector<Projected>& proj = this->proj;
    const std::vector<float>&zmin = this->zmin, &amin = this->amin, &zcarve = this->zcarve,
          &zcarve_lo = this->zcarve_lo;
    const bool weighted = this->weighted;
    const float tol = this->tol;
    const size_t n_px = this->n_px;
    // Accumulation, four pixels of a row at a time: w = exp(-r^2 / 2) inside the cutoff,
    // into the front layer where the splat is within depth_tolerance of the visible
    // surface, else the back layer; the other layer and the pixels outside get zero
    // weights, which leave every sum as it was.
    std::vector<float>& zfront = tb.zfront;  // the front layer's far bound
    zfront.resize(n_px);
    for (size_t k = 0; k < n_px; ++k) zfront[k] = zmin[k] * tol;
    Layers &front = tb.front, &back = tb.back;
    front.reset(n_px, true);
    back.reset(n_px, false);
    // w = t^4 with t = exp(-r^2 / 8), and w^colour_power for colour_power = q / 4 (q =
    // 4..16, the default 1.25 among them) is t^q: one exp a fragment; other powers take
    // a second exp.
    const double q4 = 4 * o.colour_power;
    const int quarters = q4 == std::floor(q4) && q4 >= 4 && q4 <= 16 ? static_cast<int>(q4) : 0;
    const float colour_power = static_cast<float>(o.colour_power);
    const float4 inf4 = splat4(std::numeric_limits<float>::infinity());
    const float4 zero = splat4(0.0f), one = splat4(1.0f);
    int4 frags4 = {0, 0, 0, 0};                // fragments inside the cutoff, by lane
    const bool carve_lo = !zcarve_lo.empty();  // some pixel's carve has a near end
    for (uint32_t i : bin()) {
      const Projected& p = proj[i];
      if (p.evidence) continue;
      const bool view_weighted = p.view_a >= 0;
      visit4(p, false, [&](size_t px, float4 r2, int4 in) {
        frags4 -= in;
        if (weighted) {
          const int4 carved = p.z < load4(&zcarve[px]);
          in &= carve_lo ? ~(carved & (p.z >= load4(&zcarve_lo[px]))) : ~carved;
        }
        // The geometric weight w = t^4 whatever the colour power, so coverage, alpha and
        // depth are the same bits at every power; the colour weight kw = w^colour_power.
        const float4 e = exp4_nonpositive(-0.125f * r2), e2 = e * e;
        const float4 w = select4(in, e2 * e2, zero);
        float4 kw = w;
        if (quarters) {
          for (int k = 4; k < quarters; ++k) kw *= e;
        } else {
          kw = select4(in, exp4_nonpositive(-0.5f * colour_power * r2), zero);
        }
        float4 cw = w;
        if (view_weighted) {  // Sect. 6: ((a_min + e) / (a + e))^p, the two powers taken apart
          const float4 am = load4(&amin[px]);
          const float4 vwf = select4(am < inf4, min4(one, am * p.view_b) + 1e-6f, one);
          cw = w * vwf;
          kw *= vwf;
        }
        const int4 in_front = p.z <= load4(&zfront[px]);
        front.add4(px, select4(in_front, w, zero), select4(in_front, cw, zero),
                   select4(in_front, kw, zero), p);
        const int4 in_back = in & ~in_front;  // rare: behind the surface, at silhouettes
        if (any4(in_back)) {
          back.add4(px, select4(in_back, w, zero), select4(in_back, cw, zero),
                    select4(in_back, kw, zero), p);
        }
      });
    }
    for (int k = 0; k < 4; ++k) frags_ += static_cast<uint64_t>(frags4[k]);
  }

  void resolve(Image* out) const {
    // The members a pass uses, as locals: the passes read as they did before they were methods.
    const std::vector<float>&zmin = this->zmin, &zany = this->zany;
    const int x0 = this->x0, y0 = this->y0, x1 = this->x1, y1 = this->y1, stride = this->stride;
    // Resolve: front over back, premultiplied.
    for (int y = y0; y < y1; ++y) {
      for (int x = x0; x < x1; ++x) {
        const size_t lp = static_cast<size_t>(y - y0) * stride + (x - x0);
        const size_t ip = static_cast<size_t>(y) * cam.width + x;
        const int k4 = static_cast<int>(lp & 3);
        const Sums& fs = tb.front.at(lp);
        const Sums& bs = tb.back.at(lp);
        float* dst = &out->rgba[4 * ip];
        auto coverage = [&](float wc) {
          return static_cast<float>(std::min(1.0, wc / o.coverage_weight));
        };
        const float fwc = fs.wc[k4], bwc = bs.wc[k4];
        float af = 0, ab = 0;
        if (fwc > 0) af = (fs.wa[k4] / fwc) * coverage(fwc);
        if (bwc > 0) ab = (bs.wa[k4] / bwc) * coverage(bwc);
        const float a = af + (1 - af) * ab;
        const float fc[3] = {fs.r[k4], fs.g[k4], fs.b[k4]};
        const float bc[3] = {bs.r[k4], bs.g[k4], bs.b[k4]};
        const float fk = fs.wk[k4], bk = bs.wk[k4];  // the colour weights' sums
        for (int k = 0; k < 3; ++k) {
          const float cf = fwc > 0 && fk > 0 ? fc[k] / fk : 0,
                      cb = bwc > 0 && bk > 0 ? bc[k] / bk : 0;
          dst[k] = af * cf + (1 - af) * ab * cb;
        }
        dst[3] = a;
        if (!zany.empty()) {
          const float zn = std::isfinite(zmin[lp]) ? zmin[lp] : zany[lp];
          if (std::isfinite(zn)) out->z_nearest[ip] = zn;
        }
        if (fs.w[k4] > 0) {
          out->z[ip] = fs.wz[k4] / fs.w[k4];
          out->id[ip] = static_cast<uint32_t>(fs.id[k4]);
        } else if (bs.w[k4] > 0) {
          out->z[ip] = bs.wz[k4] / bs.w[k4];
          out->id[ip] = static_cast<uint32_t>(bs.id[k4]);
        } else {
          out->z[ip] = 0;  // empty (Image)
          out->id[ip] = 0;
        }
      }
    }
  }

  uint64_t fragments() const { return frags_; }

 private:
  static void min_into(float* z, int4 in, float zs) {
    const float4 old = load4(z);
    store4(z, select4(in, min4(old, splat4(zs)), old));
  }
  // The columns [*xl, *xr] of row y inside the splat's ellipse r^2 <= r2max (a little
  // wider for rounding; callers test r^2 itself) and the tile; false if none.
  bool row_span(const Projected& p, int y, float r2max, int* xl, int* xr) const {
    const float dy = y - p.v;
    const float disc = p.b * p.b * dy * dy - p.a * (p.c * dy * dy - r2max);
    if (disc < -1e-3f * p.a * r2max) return false;
    const float half = std::sqrt(std::max(disc, 0.0f)) * p.inv_a + 1e-2f,
                mid = p.u - p.b * dy * p.inv_a;
    const int lo = std::max(p.x0, x0), hi = std::min(p.x1, x1 - 1);
    // Clamped to just outside the box, then rounded inwards.
    const float l = std::clamp(mid - half, lo - 1.0f, hi + 1.0f),
                r = std::clamp(mid + half, lo - 1.0f, hi + 1.0f);
    *xl = std::max(lo, ceil_to_int(l));
    *xr = std::min(hi, floor_to_int(r));
    return *xl <= *xr;
  }
  // Calls fn(first pixel, r^2, lanes inside) for every group of four neighbouring
  // pixels of a row that meets the splat's ellipse r^2 <= r2max inside the tile (the
  // core, r2max = 1, for the depth and view passes; the cutoff for accumulation).
  template <class Fn>
  void visit4(const Projected& p, bool core, Fn&& fn) const {
    // The tile's bounds as locals, as the lambda this was held them (fn's integer-vector
    // stores may alias int members).
    const int x0 = this->x0, y0 = this->y0, x1 = this->x1, y1 = this->y1, stride = this->stride;
    const float4 lane = {0.0f, 1.0f, 2.0f, 3.0f};
    const float r2max = core ? core2 : cut2;
    core = core && core_boxes;  // else the cutoff's box holds the core too
    // The ellipse's box (the core's or the cutoff's) inside the tile: every pixel of
    // r^2 <= r2max lies in it (those outside fail the r^2 test below).
    const int ya = std::max(core ? int{p.core[1]} : p.y0, y0),
              yb = std::min(core ? int{p.core[3]} : p.y1, y1 - 1);
    const int xa = std::max(core ? int{p.core[0]} : p.x0, x0),
              xb = std::min(core ? int{p.core[2]} : p.x1, x1 - 1);
    if (xa > xb) return;
    // Within one group of four columns, each row's span (a square root) would save
    // nothing: the group is tested whole, its lanes by r^2 alone, which every pixel
    // of the span passes and every pixel outside it fails.
    const bool one_group = ((xa - x0) >> 2) == ((xb - x0) >> 2);
    for (int y = ya; y <= yb; ++y) {
      int xl = xa, xr = xb;
      if (!one_group && !row_span(p, y, r2max, &xl, &xr)) continue;
      const float dy = y - p.v;
      const size_t row = static_cast<size_t>(y - y0) * stride;
      for (int gx = (xl - x0) & ~3; gx <= xr - x0; gx += 4) {
        const float4 xs = lane + static_cast<float>(x0 + gx);
        const float4 dx = xs - p.u;
        const float4 r2 = p.a * dx * dx + 2 * p.b * dx * dy + p.c * dy * dy;
        const int4 in =
            (xs >= static_cast<float>(xl)) & (xs <= static_cast<float>(xr)) & (r2 <= r2max);
        if (one_group && !any4(in)) continue;
        fn(row + gx, r2, in);
      }
    }
  }

  static constexpr float kInf = std::numeric_limits<float>::infinity();
  const FrameTiles& f_;
  const Camera& cam;
  const SplatOptions& o;
  const std::vector<Projected>& proj;
  const int stride;
  const bool core_boxes;
  const float core2, cut2;
  const size_t t_;
  TileBuffers& tb;
  std::vector<float>& zmin;       // the visible surface's depth
  std::vector<float>& zany;       // keep_nearest_depth: any splat's nearest, where no core is
  std::vector<float>& amin;       // view weighting: (a_min + e)^view_power
  std::vector<float>& zcarve;     // free space: samples nearer are dropped from the pixel
  std::vector<float>& zcarve_lo;  // where a pixel's carve has a near end too (else empty)
  const bool weighted = !o.camera_centres.empty();
  const float tol = 1.0f + static_cast<float>(o.depth_tolerance);
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  size_t n_px = 0;
  uint64_t frags_ = 0;
};

}  // namespace

void splat_render(const std::vector<SliceSample>& samples, const Camera& cam, const SplatOptions& o,
                  Image* out, SplatStats* stats, SplatScratch* scratch) {
  const auto start = std::chrono::steady_clock::now();
  // Not cleared: the tiles' resolve writes every pixel (a clear was a serial pass over
  // 19 MB at 1024 x 768).
  out->size_for_overwrite(cam.width, cam.height);
  if (o.keep_nearest_depth)
    out->z_nearest.assign(static_cast<size_t>(cam.width) * cam.height, 0.0f);
  const int tpx = std::max(8, o.tile_px);
  const int tiles_x = (cam.width + tpx - 1) / tpx, tiles_y = (cam.height + tpx - 1) / tpx;
  tbb::task_arena arena(o.threads > 0 ? o.threads : tbb::task_arena::automatic);

  std::unique_ptr<SplatScratch> own;
  if (!scratch) scratch = (own = std::make_unique<SplatScratch>()).get();
  SplatScratch::Buffers& buf = scratch->buffers();
  // 1. Project (parallel; every entry is written).
  std::vector<Projected>& proj = buf.proj;
  std::vector<uint8_t>& ok = buf.ok;
  size_for(&proj, samples.size());
  size_for(&ok, samples.size());
  const double rmax = o.max_radius_px / o.cutoff;
  const bool core_boxes = cam.width <= 65535 && cam.height <= 65535;
  ViewTerms vt{cam.centre(), rmax * rmax, srgb_to_linear_table(), {}, core_boxes};
  if (!o.depth_error.empty()) {
    for (const Eigen::Matrix4d& m : o.object_to_capture) {
      const Eigen::Matrix3d a = m.topLeftCorner<3, 3>();
      vt.capture_to_object.push_back(m(3, 3) != 0 && a.determinant() != 0
                                         ? Eigen::Matrix3d(a.inverse())
                                         : Eigen::Matrix3d::Zero());
    }
  }
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, samples.size(), 4096), [&](const auto& r) {
      for (size_t i = r.begin(); i != r.end(); ++i) {
        ok[i] = project(samples[i], cam, o, vt, &proj[i]) ? 1 : 0;
      }
    });
  });
  // 2. Bin into screen tiles in input order (deterministic): a counting sort over chunks
  // of samples, counted and scattered in parallel, each tile's list in input order.
  const size_t n_tiles = static_cast<size_t>(tiles_x) * tiles_y;
  constexpr size_t kChunk = 1 << 16;
  const size_t n_chunks = (proj.size() + kChunk - 1) / kChunk;
  std::vector<uint32_t>& at = buf.at;
  at.assign(n_chunks * n_tiles, 0);
  // x / tpx for a pixel x >= 0 as (x m) >> 32, m = floor(2^32 / tpx) + 1: exact while
  // x tpx < 2^32 (the excess x (m - 2^32 / tpx) / 2^32 stays below 1 / tpx), without a
  // division a splat corner.
  const uint64_t tile_m = (uint64_t{1} << 32) / static_cast<uint64_t>(tpx) + 1;
  const bool small =
      static_cast<uint64_t>(std::max(cam.width, cam.height)) * static_cast<uint64_t>(tpx) <
      (uint64_t{1} << 32);
  auto tile_of = [&](int x) {
    return small ? static_cast<int>((static_cast<uint64_t>(x) * tile_m) >> 32) : x / tpx;
  };
  auto each_tile = [&](const Projected& p, auto&& fn) {
    const int tx0 = tile_of(p.x0), tx1 = tile_of(p.x1), ty1 = tile_of(p.y1);
    for (int ty = tile_of(p.y0); ty <= ty1; ++ty) {
      for (int tx = tx0; tx <= tx1; ++tx) fn(static_cast<size_t>(ty) * tiles_x + tx);
    }
  };
  // Per chunk, beside the tile counts: a cutout's evidence (neither a splat nor culled)
  // and the culled samples, counted here rather than in a serial pass over every
  // projected splat.
  std::vector<uint64_t> chunk_culled(n_chunks, 0), chunk_evidence(n_chunks, 0);
  arena.execute([&] {
    tbb::parallel_for(size_t{0}, n_chunks, [&](size_t c) {
      uint32_t* count = &at[c * n_tiles];
      uint64_t culled = 0, evidence = 0;
      for (size_t i = c * kChunk; i < std::min(proj.size(), (c + 1) * kChunk); ++i) {
        if (proj[i].evidence)
          ++evidence;
        else
          culled += ok[i] == 0;
        if (ok[i]) each_tile(proj[i], [&](size_t t) { ++count[t]; });
      }
      chunk_culled[c] = culled;
      chunk_evidence[c] = evidence;
    });
  });
  std::vector<size_t> tile_begin(n_tiles + 1, 0);
  size_t total = 0;
  for (size_t t = 0; t < n_tiles; ++t) {
    tile_begin[t] = total;
    for (size_t c = 0; c < n_chunks; ++c) {
      const uint32_t k = at[c * n_tiles + t];
      at[c * n_tiles + t] = static_cast<uint32_t>(total);
      total += k;
    }
  }
  tile_begin[n_tiles] = total;
  std::vector<uint32_t>& binned = buf.binned;
  size_for(&binned, total);
  arena.execute([&] {
    tbb::parallel_for(size_t{0}, n_chunks, [&](size_t c) {
      uint32_t* next = &at[c * n_tiles];
      for (size_t i = c * kChunk; i < std::min(proj.size(), (c + 1) * kChunk); ++i) {
        if (ok[i])
          each_tile(proj[i], [&](size_t t) { binned[next[t]++] = static_cast<uint32_t>(i); });
      }
    });
  });
  const uint64_t culled = std::accumulate(chunk_culled.begin(), chunk_culled.end(), uint64_t{0});
  const uint64_t evidence =
      std::accumulate(chunk_evidence.begin(), chunk_evidence.end(), uint64_t{0});
  // 3. Each tile: its depth pass, view weights, accumulation and resolve (TileRender).
  std::vector<Eigen::Vector3d> centres_in_view;
  for (const Eigen::Vector3d& c : o.camera_centres) centres_in_view.push_back(cam.R * c + cam.t);
  const FrameTiles frame{cam,
                         o,
                         proj,
                         binned,
                         tile_begin,
                         tpx,
                         tiles_x,
                         (tpx + 3) & ~3,
                         core_boxes,
                         static_cast<float>(o.surface_radius * o.surface_radius),
                         static_cast<float>(o.cutoff * o.cutoff),
                         cam.K.inverse(),
                         std::move(centres_in_view)};
  std::atomic<uint64_t> fragments{0};
  arena.execute([&] {
    tbb::parallel_for(size_t{0}, n_tiles, [&](size_t t) {
      TileRender tile(frame, t, &buf.tiles.local());
      tile.depth_pass();
      tile.view_pass();
      tile.accumulate();
      tile.resolve(out);
      fragments += tile.fragments();
    });
  });
  if (stats) {
    stats->splats += samples.size() - evidence;
    stats->culled += culled;
    stats->fragments += fragments.load();
    stats->seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
}

}  // namespace hv
