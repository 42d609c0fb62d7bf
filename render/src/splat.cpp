#include "render/splat.h"

#include "render/src/float4.h"

#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>

#include <Eigen/Core>
#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

namespace hv {
namespace {

// A splat after projection: screen centre, inverse screen covariance (conic), depth.
struct Projected {
  float u, v;         // pixel coordinates (column, row from the top)
  float a, b, c;      // conic: r^2 = a du^2 + 2 b du dv + c dv^2
  float inv_a;        // 1 / a
  float z;
  int x0, y0, x1, y1; // pixel bounding box, inclusive
  float view_a;       // angle at the sample between its capture camera and the view, degrees
                      // (-1: not weighted by view)
  float view_la;      // log(view_a + kViewEpsDeg)
  float rgb[3];       // linear colour
  float alpha;        // boundary_alpha for kFlagBoundary samples, else 1
  uint32_t label;
  uint16_t camera;
  bool measured_here; // object 0: not moved since its camera saw it
};

constexpr double kViewEpsDeg = 0.1;  // keeps the weights finite at a capture camera's own view

bool project(const SliceSample& s, const Camera& cam, const SplatOptions& o, Projected* p) {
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
  S(0, 0) += o.lowpass;
  S(1, 1) += o.lowpass;
  // Clamp huge footprints (samples grazing the camera) to max_radius.
  const double tr = S.trace(), det = S.determinant();
  const double lmax = 0.5 * tr + std::sqrt(std::max(0.0, 0.25 * tr * tr - det));
  const double rmax = o.max_radius_px / o.cutoff;
  if (lmax > rmax * rmax) S *= (rmax * rmax) / lmax;
  const double d = S.determinant();
  if (!(d > 0)) return false;
  const double radius = o.cutoff * std::sqrt(std::min(lmax, rmax * rmax));
  p->u = static_cast<float>(u);
  p->v = static_cast<float>(v);
  p->a = static_cast<float>(S(1, 1) / d);
  p->b = static_cast<float>(-S(0, 1) / d);
  p->c = static_cast<float>(S(0, 0) / d);
  p->inv_a = 1.0f / p->a;
  p->z = static_cast<float>(q.z());
  p->x0 = std::max(0, static_cast<int>(std::ceil(u - radius)));
  p->x1 = std::min(cam.width - 1, static_cast<int>(std::floor(u + radius)));
  p->y0 = std::max(0, static_cast<int>(std::ceil(v - radius)));
  p->y1 = std::min(cam.height - 1, static_cast<int>(std::floor(v + radius)));
  for (int k = 0; k < 3; ++k) p->rgb[k] = srgb_to_linear(s.colour[k]);
  p->alpha = (s.flags & kFlagBoundary) ? static_cast<float>(o.boundary_alpha) : 1.0f;
  p->label = s.label;
  p->camera = s.camera;
  p->measured_here = s.object == 0;
  p->view_a = -1.0f;
  if (!o.camera_centres.empty() && s.camera < o.camera_centres.size()) {
    Eigen::Vector3d to_view = cam.centre() - x, at = x;
    bool known = true;
    if (s.object > 0 && s.object < o.object_to_capture.size()) {  // back to where it was captured
      const Eigen::Matrix4d& m = o.object_to_capture[s.object];
      known = m(3, 3) != 0;
      to_view = m.topLeftCorner<3, 3>() * to_view;
      at = m.topLeftCorner<3, 3>() * x + m.topRightCorner<3, 1>();
    }
    if (known) {
      const Eigen::Vector3d to_capture = (o.camera_centres[s.camera] - at).normalized();
      const double a = std::acos(std::clamp(to_view.normalized().dot(to_capture), -1.0, 1.0)) * 180.0 / M_PI;
      p->view_a = static_cast<float>(a);
      p->view_la = static_cast<float>(std::log(a + kViewEpsDeg));
    }
  }
  return p->x0 <= p->x1 && p->y0 <= p->y1;
}

// A tile's front or back layer, one array per sum (pixels in rows of `stride`, a
// multiple of 4, so four neighbouring pixels of a row are one float4).
struct Layers {
  std::vector<float> r, g, b;
  std::vector<float> w, wc, wa, wz, wk;  // geometric, colour and alpha (view-weighted), depth, colour
  std::vector<float> best_w;
  std::vector<uint32_t> id;
  explicit Layers(size_t n) : r(n), g(n), b(n), w(n), wc(n), wa(n), wz(n), wk(n), best_w(n), id(n) {}
  // Adds four pixels' fragments of one splat (w: geometric weight, 0 where none; cw: w
  // times the view weight; kw: the colour weight, w^colour_power times the view weight),
  // each sum in splat order.
  void add4(size_t px, float4 w4, float4 cw4, float4 kw4, const Projected& p) {
    store4(&r[px], load4(&r[px]) + kw4 * p.rgb[0]);
    store4(&g[px], load4(&g[px]) + kw4 * p.rgb[1]);
    store4(&b[px], load4(&b[px]) + kw4 * p.rgb[2]);
    store4(&wk[px], load4(&wk[px]) + kw4);
    store4(&wc[px], load4(&wc[px]) + cw4);
    store4(&w[px], load4(&w[px]) + w4);
    store4(&wa[px], load4(&wa[px]) + cw4 * p.alpha);
    store4(&wz[px], load4(&wz[px]) + w4 * p.z);
    const float4 best = load4(&best_w[px]);
    const int4 better = w4 > best;
    store4(&best_w[px], select4(better, w4, best));
    const int4 ids = load4(&id[px]);
    store4(&id[px], (better & static_cast<int32_t>(p.label)) | (ids & ~better));
  }
};

}  // namespace

struct SplatScratch::Buffers {
  std::vector<Projected> proj;
  std::vector<uint8_t> ok;
  std::vector<uint32_t> at;      // per chunk and tile: count, then start
  std::vector<uint32_t> binned;  // splat indices, tile after tile
};

SplatScratch::SplatScratch() : b_(std::make_unique<Buffers>()) {}
SplatScratch::~SplatScratch() = default;
SplatScratch::SplatScratch(SplatScratch&&) noexcept = default;
SplatScratch& SplatScratch::operator=(SplatScratch&&) noexcept = default;

size_t splat_bytes_per_sample() { return sizeof(Projected) + 1 /* ok */ + 2 * sizeof(uint32_t) /* bins */; }

void splat_render(const std::vector<SliceSample>& samples, const Camera& cam,
                  const SplatOptions& o, Image* out, SplatStats* stats, SplatScratch* scratch) {
  const auto start = std::chrono::steady_clock::now();
  out->resize(cam.width, cam.height);
  if (o.keep_nearest_depth) out->z_nearest.assign(static_cast<size_t>(cam.width) * cam.height, 0.0f);
  const int tpx = std::max(8, o.tile_px);
  const int tiles_x = (cam.width + tpx - 1) / tpx, tiles_y = (cam.height + tpx - 1) / tpx;
  tbb::task_arena arena(o.threads > 0 ? o.threads : tbb::task_arena::automatic);

  std::unique_ptr<SplatScratch> own;
  if (!scratch) scratch = (own = std::make_unique<SplatScratch>()).get();
  SplatScratch::Buffers& buf = scratch->buffers();
  // 1. Project (parallel; every entry is written).
  std::vector<Projected>& proj = buf.proj;
  std::vector<uint8_t>& ok = buf.ok;
  proj.resize(samples.size());
  ok.resize(samples.size());
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, samples.size(), 4096), [&](const auto& r) {
      for (size_t i = r.begin(); i != r.end(); ++i) {
        ok[i] = project(samples[i], cam, o, &proj[i]) ? 1 : 0;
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
  auto each_tile = [&](const Projected& p, auto&& fn) {
    for (int ty = p.y0 / tpx; ty <= p.y1 / tpx; ++ty) {
      for (int tx = p.x0 / tpx; tx <= p.x1 / tpx; ++tx) fn(static_cast<size_t>(ty) * tiles_x + tx);
    }
  };
  arena.execute([&] {
    tbb::parallel_for(size_t{0}, n_chunks, [&](size_t c) {
      uint32_t* count = &at[c * n_tiles];
      for (size_t i = c * kChunk; i < std::min(proj.size(), (c + 1) * kChunk); ++i) {
        if (ok[i]) each_tile(proj[i], [&](size_t t) { ++count[t]; });
      }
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
  binned.resize(total);
  arena.execute([&] {
    tbb::parallel_for(size_t{0}, n_chunks, [&](size_t c) {
      uint32_t* next = &at[c * n_tiles];
      for (size_t i = c * kChunk; i < std::min(proj.size(), (c + 1) * kChunk); ++i) {
        if (ok[i]) each_tile(proj[i], [&](size_t t) { binned[next[t]++] = static_cast<uint32_t>(i); });
      }
    });
  });
  uint64_t culled = 0;
  for (uint8_t k : ok) culled += k == 0;
  struct Bin {
    const uint32_t* b;
    const uint32_t* e;
    const uint32_t* begin() const { return b; }
    const uint32_t* end() const { return e; }
  };
  auto bin = [&](size_t t) { return Bin{binned.data() + tile_begin[t], binned.data() + tile_begin[t + 1]}; };
  // The view's inverse intrinsics and the capture cameras' centres in view coordinates,
  // for the free-space rule.
  const Eigen::Matrix3d kinv = cam.K.inverse();
  std::vector<Eigen::Vector3d> centres_in_view;
  for (const Eigen::Vector3d& c : o.camera_centres) centres_in_view.push_back(cam.R * c + cam.t);

  // 3. Each tile: depth pass, then accumulation into front and back layers.
  const float core2 = 1.0f, cut2 = static_cast<float>(o.cutoff * o.cutoff);
  const int stride = (tpx + 3) & ~3;  // a tile's pixel rows in its arrays
  std::atomic<uint64_t> fragments{0};
  arena.execute([&] {
    tbb::parallel_for(size_t{0}, n_tiles, [&](size_t t) {
      const int tx = static_cast<int>(t % tiles_x), ty = static_cast<int>(t / tiles_x);
      const int x0 = tx * tpx, y0 = ty * tpx;
      const int x1 = std::min(cam.width, x0 + tpx), y1 = std::min(cam.height, y0 + tpx);
      const size_t n_px = static_cast<size_t>(stride) * (y1 - y0);
      std::vector<float> zmin(n_px, std::numeric_limits<float>::infinity());
      // keep_nearest_depth: the nearest depth of any splat reaching a pixel, where no core does.
      std::vector<float> zany(o.keep_nearest_depth ? n_px : 0, std::numeric_limits<float>::infinity());
      uint64_t frags = 0;
      // The columns [*xl, *xr] of row y inside the splat's ellipse r^2 <= r2max (a little
      // wider for rounding; callers test r^2 itself) and the tile; false if none.
      auto row_span = [&](const Projected& p, int y, float r2max, int* xl, int* xr) {
        const float dy = y - p.v;
        const float disc = p.b * p.b * dy * dy - p.a * (p.c * dy * dy - r2max);
        if (disc < -1e-3f * p.a * r2max) return false;
        const float half = std::sqrt(std::max(disc, 0.0f)) * p.inv_a + 1e-2f, mid = p.u - p.b * dy * p.inv_a;
        const int lo = std::max(p.x0, x0), hi = std::min(p.x1, x1 - 1);
        // ceil and floor by conversion (SSE2 has no rounding instruction), inside the box.
        const float l = std::clamp(mid - half, lo - 1.0f, hi + 1.0f), r = std::clamp(mid + half, lo - 1.0f, hi + 1.0f);
        const int li = static_cast<int>(l), ri = static_cast<int>(r);
        *xl = std::max(lo, li + (static_cast<float>(li) < l));
        *xr = std::min(hi, ri - (static_cast<float>(ri) > r));
        return *xl <= *xr;
      };
      // Calls fn(pixel, r^2) for the tile's pixels of the splat's ellipse r^2 <= r2max:
      // the core (r2max = 1) for the depth and view passes.
      auto visit = [&](const Projected& p, float r2max, auto&& fn) {
        const int ya = std::max(p.y0, y0), yb = std::min(p.y1, y1 - 1);
        for (int y = ya; y <= yb; ++y) {
          int xl, xr;
          if (!row_span(p, y, r2max, &xl, &xr)) continue;
          const float dy = y - p.v;
          for (int x = xl; x <= xr; ++x) {
            const float dx = x - p.u;
            const float r2 = p.a * dx * dx + 2 * p.b * dx * dy + p.c * dy * dy;
            fn(static_cast<size_t>(y - y0) * stride + (x - x0), r2);
          }
        }
      };
      for (uint32_t i : bin(t)) {
        const Projected& p = proj[i];
        visit(p, core2, [&](size_t px, float r2) {
          if (r2 <= core2) zmin[px] = std::min(zmin[px], p.z);
        });
        if (!zany.empty()) {
          visit(p, cut2, [&](size_t px, float r2) {
            if (r2 <= cut2) zany[px] = std::min(zany[px], p.z);
          });
        }
      }
      // View weighting: per pixel, the smallest view angle a_min among the splats whose
      // core forms the visible surface; a sample's colour weight is
      // ((a_min + e) / (a + e))^view_power, so the camera nearest the view dominates
      // wherever it sees the surface, reproduces its own view, and cameras blend
      // smoothly where they see it about equally well (unstructured lumigraph rendering [4]).
      const bool weighted = !o.camera_centres.empty();
      std::vector<float> amin(weighted ? n_px : 0, std::numeric_limits<float>::infinity());
      // Free space: samples nearer than zcarve are dropped from the pixel (below).
      std::vector<float> zcarve(weighted ? n_px : 0, 0.0f);
      const float tol = 1.0f + static_cast<float>(o.depth_tolerance);
      if (weighted) {
        // Per pixel: the cameras whose cores form the front surface, and behind it the
        // core of the best-placed camera (smallest view angle) with its depth.
        std::vector<uint64_t> front_cams(n_px, 0);
        std::vector<float> back_a(n_px, std::numeric_limits<float>::infinity()), back_z(n_px, 0.0f);
        std::vector<uint16_t> back_cam(n_px, 0);
        for (uint32_t i : bin(t)) {
          const Projected& p = proj[i];
          if (p.view_a < 0) continue;
          visit(p, core2, [&](size_t px, float r2) {
            if (r2 > core2) return;
            if (p.z <= zmin[px] * tol) {
              amin[px] = std::min(amin[px], p.view_a);
              if (p.camera < 64) front_cams[px] |= uint64_t{1} << p.camera;
            } else if (p.measured_here && p.view_a < back_a[px]) {
              back_a[px] = p.view_a;
              back_z[px] = p.z;
              back_cam[px] = p.camera;
            }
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
            if (!std::isfinite(back_a[lp]) || !std::isfinite(zmin[lp])) continue;
            const uint16_t c = back_cam[lp];
            // It saw the front too (a real edge); past 64 cameras that is not tracked: keep.
            if (c >= 64 || ((front_cams[lp] >> c) & 1)) continue;
            const double row = cam.bottom_left_origin ? cam.height - 1 - y : y;
            const Eigen::Vector3d ray = kinv * Eigen::Vector3d(x, row, 1.0);  // z = 1
            const double zf = zmin[lp], zb = back_z[lp];
            const Eigen::Vector3d& a = centres_in_view[c];
            if (!(zb - a.z() > 1e-9) || zf <= a.z()) continue;
            const double sight = (zf - a.z()) / (zb - a.z());  // along a -> far point, at the front's depth
            const Eigen::Vector3d at = a + sight * (ray * zb - a);
            const double off_px = cam.K(0, 0) * (at - ray * zf).head<2>().norm() / zf;
            if (off_px > 1.0) continue;
            zcarve[lp] = zb / tol;
            zmin[lp] = zb;
            amin[lp] = back_a[lp];
          }
        }
        // a_min as log(a_min + e); +inf where no core formed the surface (no weighting).
        for (float& a : amin) a = std::isfinite(a) ? static_cast<float>(std::log(a + kViewEpsDeg)) : a;
      }
      // Accumulation, four pixels of a row at a time: w = exp(-r^2 / 2) inside the cutoff,
      // into the front layer where the splat is within depth_tolerance of the visible
      // surface, else the back layer; the other layer and the pixels outside get zero
      // weights, which leave every sum as it was.
      Layers front(n_px), back(n_px);
      const float power = static_cast<float>(o.view_power);
      const float colour_power = static_cast<float>(o.colour_power);
      const bool sharp = colour_power != 1.0f;
      const float4 lane = {0.0f, 1.0f, 2.0f, 3.0f};
      const float4 inf4 = splat4(std::numeric_limits<float>::infinity());
      int4 frags4 = {0, 0, 0, 0};  // fragments inside the cutoff, by lane
      for (uint32_t i : bin(t)) {
        const Projected& p = proj[i];
        const bool view_weighted = p.view_a >= 0;
        const int ya = std::max(p.y0, y0), yb = std::min(p.y1, y1 - 1);
        for (int y = ya; y <= yb; ++y) {
          int xl, xr;
          if (!row_span(p, y, cut2, &xl, &xr)) continue;
          const float dy = y - p.v;
          const size_t row = static_cast<size_t>(y - y0) * stride;
          for (int gx = (xl - x0) & ~3; gx <= xr - x0; gx += 4) {
            const size_t px = row + gx;
            const float4 xs = lane + static_cast<float>(x0 + gx);
            const float4 dx = xs - p.u;
            const float4 r2 = p.a * dx * dx + 2 * p.b * dx * dy + p.c * dy * dy;
            int4 in = (xs >= static_cast<float>(xl)) & (xs <= static_cast<float>(xr)) & (r2 <= cut2);
            frags4 -= in;
            if (weighted) in &= ~(p.z < load4(&zcarve[px]));
            const float4 w = select4(in, exp4_nonpositive(-0.5f * r2), splat4(0.0f));
            float4 cw = w;
            float4 vwf = splat4(1.0f);
            if (view_weighted) {  // Sect. 6: ((a_min + e) / (a + e))^p
              const float4 am = load4(&amin[px]);
              const float4 vw = exp4_nonpositive(power * min4(splat4(0.0f), am - p.view_la)) + 1e-6f;
              vwf = select4(am < inf4, vw, splat4(1.0f));
              cw = w * vwf;
            }
            float4 kw = cw;  // colour: w^colour_power, view-weighted
            if (sharp) kw = select4(in, exp4_nonpositive(-0.5f * colour_power * r2), splat4(0.0f)) * vwf;
            const int4 in_front = p.z <= load4(&zmin[px]) * tol;
            const float4 zero = splat4(0.0f);
            front.add4(px, select4(in_front, w, zero), select4(in_front, cw, zero), select4(in_front, kw, zero), p);
            const int4 in_back = in & ~in_front;  // rare: behind the surface, at silhouettes
            if ((in_back[0] | in_back[1] | in_back[2] | in_back[3]) != 0) {
              back.add4(px, select4(in_back, w, zero), select4(in_back, cw, zero), select4(in_back, kw, zero), p);
            }
          }
        }
      }
      for (int k = 0; k < 4; ++k) frags += static_cast<uint64_t>(frags4[k]);
      // Resolve: front over back, premultiplied.
      for (int y = y0; y < y1; ++y) {
        for (int x = x0; x < x1; ++x) {
          const size_t lp = static_cast<size_t>(y - y0) * stride + (x - x0);
          const size_t ip = static_cast<size_t>(y) * cam.width + x;
          float* dst = &out->rgba[4 * ip];
          auto coverage = [&](float wc) { return static_cast<float>(std::min(1.0, wc / o.coverage_weight)); };
          const float fwc = front.wc[lp], bwc = back.wc[lp];
          float af = 0, ab = 0;
          if (fwc > 0) af = (front.wa[lp] / fwc) * coverage(fwc);
          if (bwc > 0) ab = (back.wa[lp] / bwc) * coverage(bwc);
          const float a = af + (1 - af) * ab;
          const float fc[3] = {front.r[lp], front.g[lp], front.b[lp]};
          const float bc[3] = {back.r[lp], back.g[lp], back.b[lp]};
          const float fk = front.wk[lp], bk = back.wk[lp];  // the colour weights' sums
          for (int k = 0; k < 3; ++k) {
            const float cf = fwc > 0 && fk > 0 ? fc[k] / fk : 0, cb = bwc > 0 && bk > 0 ? bc[k] / bk : 0;
            dst[k] = af * cf + (1 - af) * ab * cb;
          }
          dst[3] = a;
          if (!zany.empty()) {
            const float zn = std::isfinite(zmin[lp]) ? zmin[lp] : zany[lp];
            if (std::isfinite(zn)) out->z_nearest[ip] = zn;
          }
          if (front.w[lp] > 0) {
            out->z[ip] = front.wz[lp] / front.w[lp];
            out->id[ip] = front.id[lp];
          } else if (back.w[lp] > 0) {
            out->z[ip] = back.wz[lp] / back.w[lp];
            out->id[ip] = back.id[lp];
          }
        }
      }
      fragments += frags;
    });
  });
  if (stats) {
    stats->splats += samples.size();
    stats->culled += culled;
    stats->fragments += fragments.load();
    stats->seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
}

}  // namespace hv
