#include "render/splat.h"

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
  float z;
  int x0, y0, x1, y1; // pixel bounding box, inclusive
  uint32_t index;     // into the samples
  float view_a;       // angle at the sample between its capture camera and the view, degrees
                      // (-1: not weighted by view)
  float view_la;      // log(view_a + kViewEpsDeg)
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
  p->z = static_cast<float>(q.z());
  p->x0 = std::max(0, static_cast<int>(std::ceil(u - radius)));
  p->x1 = std::min(cam.width - 1, static_cast<int>(std::floor(u + radius)));
  p->y0 = std::max(0, static_cast<int>(std::ceil(v - radius)));
  p->y1 = std::min(cam.height - 1, static_cast<int>(std::floor(v + radius)));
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

struct Layer {
  float rgb[3] = {0, 0, 0};
  float w = 0, wc = 0, wa = 0, wz = 0;  // geometric, colour and alpha (view-weighted), depth
  float best_w = 0;
  uint32_t id = 0;
  void add(const float c[3], float w_, float view_w, float alpha, float z, uint32_t label) {
    const float cw = w_ * view_w;
    for (int k = 0; k < 3; ++k) rgb[k] += cw * c[k];
    wc += cw;
    w += w_;
    wa += cw * alpha;
    wz += w_ * z;
    if (w_ > best_w) {
      best_w = w_;
      id = label;
    }
  }
};

}  // namespace

void splat_render(const std::vector<SliceSample>& samples, const Camera& cam,
                  const SplatOptions& o, Image* out, SplatStats* stats) {
  const auto start = std::chrono::steady_clock::now();
  out->resize(cam.width, cam.height);
  if (o.keep_nearest_depth) out->z_nearest.assign(static_cast<size_t>(cam.width) * cam.height, 0.0f);
  const int tpx = std::max(8, o.tile_px);
  const int tiles_x = (cam.width + tpx - 1) / tpx, tiles_y = (cam.height + tpx - 1) / tpx;
  tbb::task_arena arena(o.threads > 0 ? o.threads : tbb::task_arena::automatic);

  // 1. Project (parallel, order kept by index).
  std::vector<Projected> proj(samples.size());
  std::vector<uint8_t> ok(samples.size(), 0);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, samples.size(), 4096), [&](const auto& r) {
      for (size_t i = r.begin(); i != r.end(); ++i) {
        ok[i] = project(samples[i], cam, o, &proj[i]) ? 1 : 0;
        proj[i].index = static_cast<uint32_t>(i);
      }
    });
  });
  // 2. Bin into screen tiles in input order (deterministic): a counting sort over chunks
  // of samples, counted and scattered in parallel, each tile's list in input order.
  const size_t n_tiles = static_cast<size_t>(tiles_x) * tiles_y;
  constexpr size_t kChunk = 1 << 16;
  const size_t n_chunks = (proj.size() + kChunk - 1) / kChunk;
  std::vector<uint32_t> at(n_chunks * n_tiles, 0);  // per chunk and tile: count, then start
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
  std::vector<uint32_t> binned(total);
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
  // Linear colour of every sample, once.
  std::vector<float> lin(3 * samples.size());
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, samples.size(), 1 << 14), [&](const auto& r) {
      for (size_t i = r.begin(); i != r.end(); ++i) {
        for (int k = 0; k < 3; ++k) lin[3 * i + k] = srgb_to_linear(samples[i].colour[k]);
      }
    });
  });

  // The view's inverse intrinsics and the capture cameras' centres in view coordinates,
  // for the free-space rule.
  const Eigen::Matrix3d kinv = cam.K.inverse();
  std::vector<Eigen::Vector3d> centres_in_view;
  for (const Eigen::Vector3d& c : o.camera_centres) centres_in_view.push_back(cam.R * c + cam.t);

  // 3. Each tile: depth pass, then accumulation into front and back layers.
  const float core2 = 1.0f, cut2 = static_cast<float>(o.cutoff * o.cutoff);
  std::atomic<uint64_t> fragments{0};
  arena.execute([&] {
    tbb::parallel_for(size_t{0}, n_tiles, [&](size_t t) {
      const int tx = static_cast<int>(t % tiles_x), ty = static_cast<int>(t / tiles_x);
      const int x0 = tx * tpx, y0 = ty * tpx;
      const int x1 = std::min(cam.width, x0 + tpx), y1 = std::min(cam.height, y0 + tpx);
      const int tw = x1 - x0;
      std::vector<float> zmin(static_cast<size_t>(tw) * (y1 - y0), std::numeric_limits<float>::infinity());
      // keep_nearest_depth: the nearest depth of any splat reaching a pixel, where no core does.
      std::vector<float> zany(o.keep_nearest_depth ? zmin.size() : 0, std::numeric_limits<float>::infinity());
      std::vector<Layer> front(zmin.size()), back(zmin.size());
      uint64_t frags = 0;
      auto visit = [&](const Projected& p, auto&& fn) {
        const int ya = std::max(p.y0, y0), yb = std::min(p.y1, y1 - 1);
        const int xa = std::max(p.x0, x0), xb = std::min(p.x1, x1 - 1);
        for (int y = ya; y <= yb; ++y) {
          const float dy = y - p.v;
          // Only the columns inside the cutoff ellipse (r^2 <= cut2, a little wider for
          // rounding; fn tests r^2 itself), not the whole box.
          const float disc = p.b * p.b * dy * dy - p.a * (p.c * dy * dy - cut2);
          if (disc < -1e-3f * p.a * cut2) continue;
          const float half = std::sqrt(std::max(disc, 0.0f)) / p.a + 1e-2f, mid = p.u - p.b * dy / p.a;
          const int xl = std::max(xa, static_cast<int>(std::ceil(mid - half)));
          const int xr = std::min(xb, static_cast<int>(std::floor(mid + half)));
          for (int x = xl; x <= xr; ++x) {
            const float dx = x - p.u;
            const float r2 = p.a * dx * dx + 2 * p.b * dx * dy + p.c * dy * dy;
            fn(static_cast<size_t>(y - y0) * tw + (x - x0), r2);
          }
        }
      };
      for (uint32_t i : bin(t)) {
        const Projected& p = proj[i];
        visit(p, [&](size_t px, float r2) {
          if (r2 <= core2) zmin[px] = std::min(zmin[px], p.z);
          if (!zany.empty() && r2 <= cut2) zany[px] = std::min(zany[px], p.z);
        });
      }
      // View weighting: per pixel, the smallest view angle a_min among the splats whose
      // core forms the visible surface; a sample's colour weight is
      // ((a_min + e) / (a + e))^view_power, so the camera nearest the view dominates
      // wherever it sees the surface, reproduces its own view, and cameras blend
      // smoothly where they see it about equally well (unstructured lumigraph rendering [4]).
      const bool weighted = !o.camera_centres.empty();
      std::vector<float> amin(weighted ? zmin.size() : 0, std::numeric_limits<float>::infinity());
      // Free space: samples nearer than zcarve are dropped from the pixel (below).
      std::vector<float> zcarve(weighted ? zmin.size() : 0, 0.0f);
      const float tol = 1.0f + static_cast<float>(o.depth_tolerance);
      if (weighted) {
        // Per pixel: the cameras whose cores form the front surface, and behind it the
        // core of the best-placed camera (smallest view angle) with its depth.
        std::vector<uint64_t> front_cams(zmin.size(), 0);
        std::vector<float> back_a(zmin.size(), std::numeric_limits<float>::infinity()), back_z(zmin.size(), 0.0f);
        std::vector<uint16_t> back_cam(zmin.size(), 0);
        for (uint32_t i : bin(t)) {
          const Projected& p = proj[i];
          if (p.view_a < 0) continue;
          const SliceSample& s = samples[p.index];
          const bool measured_here = s.object == 0;  // not moved since its camera saw it
          visit(p, [&](size_t px, float r2) {
            if (r2 > core2) return;
            if (p.z <= zmin[px] * tol) {
              amin[px] = std::min(amin[px], p.view_a);
              if (s.camera < 64) front_cams[px] |= uint64_t{1} << s.camera;
            } else if (measured_here && p.view_a < back_a[px]) {
              back_a[px] = p.view_a;
              back_z[px] = p.z;
              back_cam[px] = s.camera;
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
            const size_t lp = static_cast<size_t>(y - y0) * tw + (x - x0);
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
      }
      const float power = static_cast<float>(o.view_power);
      if (weighted) {
        for (float& a : amin) a = std::isfinite(a) ? static_cast<float>(std::log(a + kViewEpsDeg)) : a;
      }
      for (uint32_t i : bin(t)) {
        const Projected& p = proj[i];
        const SliceSample& s = samples[p.index];
        const float alpha = (s.flags & kFlagBoundary) ? static_cast<float>(o.boundary_alpha) : 1.0f;
        visit(p, [&](size_t px, float r2) {
          if (r2 > cut2) return;
          ++frags;
          if (weighted && p.z < zcarve[px]) return;
          const float w = std::exp(-0.5f * r2);
          const bool in_front = p.z <= zmin[px] * tol;
          float view_w = 1.0f;
          if (p.view_a >= 0 && std::isfinite(amin[px])) {  // Sect. 6: ((a_min + e) / (a + e))^p
            view_w = std::exp(power * std::min(0.0f, amin[px] - p.view_la)) + 1e-6f;
          }
          (in_front ? front[px] : back[px]).add(&lin[3 * p.index], w, view_w, alpha, p.z, s.label);
        });
      }
      // Resolve: front over back, premultiplied.
      for (int y = y0; y < y1; ++y) {
        for (int x = x0; x < x1; ++x) {
          const size_t lp = static_cast<size_t>(y - y0) * tw + (x - x0);
          const size_t ip = static_cast<size_t>(y) * cam.width + x;
          float* dst = &out->rgba[4 * ip];
          const Layer& f = front[lp];
          const Layer& b = back[lp];
          auto coverage = [&](const Layer& l) {
            return static_cast<float>(std::min(1.0, l.wc / o.coverage_weight));
          };
          float af = 0, ab = 0;
          if (f.wc > 0) af = (f.wa / f.wc) * coverage(f);
          if (b.wc > 0) ab = (b.wa / b.wc) * coverage(b);
          const float a = af + (1 - af) * ab;
          for (int k = 0; k < 3; ++k) {
            const float cf = f.wc > 0 ? f.rgb[k] / f.wc : 0, cb = b.wc > 0 ? b.rgb[k] / b.wc : 0;
            dst[k] = af * cf + (1 - af) * ab * cb;
          }
          dst[3] = a;
          if (!zany.empty()) {
            const float zn = std::isfinite(zmin[lp]) ? zmin[lp] : zany[lp];
            if (std::isfinite(zn)) out->z_nearest[ip] = zn;
          }
          if (f.w > 0) {
            out->z[ip] = f.wz / f.w;
            out->id[ip] = f.id;
          } else if (b.w > 0) {
            out->z[ip] = b.wz / b.w;
            out->id[ip] = b.id;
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
