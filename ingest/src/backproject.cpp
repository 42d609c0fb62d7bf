#include "ingest/backproject.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>

namespace hv {

void BackprojectStats::add(const BackprojectStats& o) {
  pixels += o.pixels;
  holes += o.holes;
  rejected_discontinuity += o.rejected_discontinuity;
  rejected_grazing += o.rejected_grazing;
  clamped_grazing += o.clamped_grazing;
  boundary += o.boundary;
  surfels += o.surfels;
}

int default_slope_window(bool eight_bit_depth) { return eight_bit_depth ? 6 : 1; }

void backproject_view(const Camera& cam, uint16_t camera_index, const FrameImages& img,
                      bool world_z, float time, const BackprojectOptions& opt,
                      std::vector<Hypersurfel>* out, BackprojectStats* stats) {
  const int w = img.width, h = img.height;
  const Eigen::Vector3d c = cam.centre();
  const bool distorted = cam.k1 != 0.0 || cam.k2 != 0.0;
  const Eigen::Matrix3d c_inv = cam.R.transpose() * cam.K.inverse();  // C^-1 with C = K R
  auto ray = [&](double u, double v) -> Eigen::Vector3d {
    return distorted ? cam.ray(u, v) : Eigen::Vector3d(c_inv * Eigen::Vector3d(u, v, 1.0));
  };

  // d: the scale along r(u, v) = C^-1 (u, v, 1)^T so that x = d r + c. For camera-z depth
  // that is the depth itself; for world-z depth Z it is (Z - c_z) / r_z.
  std::vector<float> d(img.depth.size(), 0.0f);
  for (int row = 0; row < h; ++row) {
    for (int u = 0; u < w; ++u) {
      const size_t i = static_cast<size_t>(row) * w + u;
      const float z = img.depth[i];
      if (!(z > 0)) continue;
      if (!world_z) {
        d[i] = z;
      } else {
        const double rz = ray(u, cam.v_of_row(row)).z();
        const double s = std::abs(rz) > 1e-12 ? (z - c.z()) / rz : -1.0;
        d[i] = s > 0 ? static_cast<float>(s) : 0.0f;
      }
    }
  }

  const double cos_grazing = std::cos(opt.max_grazing_deg * M_PI / 180.0);
  // +v in calibration coordinates is one row down for top-left images, one row up for
  // bottom-left ones.
  const int row_step_v = cam.bottom_left_origin ? -1 : 1;
  BackprojectStats s;
  s.pixels = static_cast<uint64_t>(w) * h;
  auto depth_at = [&](int u, int row) -> float {
    if (u < 0 || u >= w || row < 0 || row >= h) return 0.0f;
    return d[static_cast<size_t>(row) * w + u];
  };
  auto continuous = [&](float a, float b) {
    return b > 0 && std::abs(b - a) <= opt.discontinuity * a;
  };
  // The least-squares depth slope along (du, dr) over the pixels up to `window` steps on
  // each side that continuous steps reach (window 1 would be the central difference, or
  // the one-sided one at an edge). Quantised depth (8-bit levels) is flat between steps:
  // a window wider than the steps sees the surface's slope.
  const int window = std::max(1, opt.slope_window);
  auto slope = [&](int u, int row, int du, int dr) {
    const float d0 = depth_at(u, row);
    double m = 1, sk = 0, skk = 0, sd = d0, skd = 0;
    for (int side : {1, -1}) {
      float prev = d0;
      for (int k = 1; k <= window; ++k) {
        const float dk = depth_at(u + side * k * du, row + side * k * dr);
        if (!continuous(prev, dk)) break;
        const double x = side * k;
        m += 1, sk += x, skk += x * x, sd += dk, skd += x * dk;
        prev = dk;
      }
    }
    return (m * skd - sk * sd) / (m * skk - sk * sk);  // m >= 2: a continuous neighbour exists
  };

  for (int row = 0; row < h; ++row) {
    for (int u = 0; u < w; ++u) {
      const size_t i = static_cast<size_t>(row) * w + u;
      const float di = d[i];
      if (!(di > 0)) {
        ++s.holes;
        continue;
      }
      const float up = depth_at(u + 1, row), um = depth_at(u - 1, row);
      const float vp = depth_at(u, row + row_step_v), vm = depth_at(u, row - row_step_v);
      const bool cup = continuous(di, up), cum = continuous(di, um);
      const bool cvp = continuous(di, vp), cvm = continuous(di, vm);
      if ((!cup && !cum) || (!cvp && !cvm)) {
        ++s.rejected_discontinuity;
        continue;
      }
      // Directional derivatives of the depth map: central where both sides are the same
      // surface (halves the effect of depth noise), one-sided at an edge; over a wider
      // window, the least-squares slope.
      const double du = window > 1   ? slope(u, row, 1, 0)
                        : cup && cum ? 0.5 * (up - um)
                        : cup        ? up - di
                                     : di - um;
      const double dv = window > 1   ? slope(u, row, 0, row_step_v)
                        : cvp && cvm ? 0.5 * (vp - vm)
                        : cvp        ? vp - di
                                     : di - vm;
      const double v = cam.v_of_row(row);
      const Eigen::Vector3d r0 = ray(u, v), ru = ray(u + 1, v), rv = ray(u, v + 1);
      const Eigen::Vector3d x = di * r0 + c;  // x = C^-1 d (u,v,1)^T + c
      const Eigen::Vector3d view = (c - x).normalized();
      Hypersurfel hs{};
      for (int k = 0; k < 3; ++k) {
        hs.position[k] = static_cast<float>(x[k]);
        hs.colour[k] = img.rgb[3 * i + k];
      }
      // The tangents with the depth slopes scaled by `scale`, Eq. (1)-(2); the normal is
      // normalise(t1 x t2) from the stored float tangents, turned to face the camera (the
      // flip is a flag, so the store can derive it again on decode). Returns the cosine of
      // the angle the surface is seen at (0: no normal).
      auto with_slopes = [&](double scale) {
        const Eigen::Vector3d t1 = (di + scale * du) * ru - di * r0;  // Eq. (1)
        const Eigen::Vector3d t2 = (di + scale * dv) * rv - di * r0;  // Eq. (2)
        for (int k = 0; k < 3; ++k) {
          hs.t1[k] = static_cast<float>(t1[k]);
          hs.t2[k] = static_cast<float>(t2[k]);
        }
        hs.flags &= static_cast<uint8_t>(~kFlagNormalFlip);
        derive_normal(&hs);
        const Eigen::Vector3d n(hs.normal[0], hs.normal[1], hs.normal[2]);
        double facing = n.dot(view);
        if (facing < 0) {
          hs.flags |= kFlagNormalFlip;
          derive_normal(&hs);
          facing = -facing;
        }
        return n.squaredNorm() > 0 ? facing : 0.0;
      };
      const double facing = with_slopes(1.0);
      if (!(facing > 0)) {
        ++s.rejected_grazing;
        continue;
      }
      if (facing < cos_grazing) {
        // Steeper than the limit: drop it, or keep its pixel's footprint with the slopes
        // scaled down (bisection on the scale) until the surface is seen at the limit.
        // Its footprint then spans its pixel across the ray but at most 1 / cos(limit)
        // pixels along the surface, instead of a smear along the ray.
        if (opt.grazing == BackprojectOptions::Grazing::kDrop ||
            !(with_slopes(0.0) >= cos_grazing)) {
          ++s.rejected_grazing;
          continue;
        }
        double lo = 0.0, hi = 1.0;  // facing(lo) >= limit > facing(hi)
        for (int it = 0; it < 24; ++it) {
          const double mid = 0.5 * (lo + hi);
          (with_slopes(mid) >= cos_grazing ? lo : hi) = mid;
        }
        with_slopes(lo);
        ++s.clamped_grazing;
      }
      hs.t = time;
      hs.camera = camera_index;
      hs.label = img.ids.empty() ? 0 : img.ids[i];
      hs.id = provenance_id(0, camera_index, i);  // the caller adds the frame
      // Boundary (for matting): the pixel is on the near side of a silhouette, i.e. a
      // neighbour inside the image is a farther surface, or a hole that continues past it
      // (a one-pixel dropout inside a surface is not a silhouette). The far side of a
      // depth edge is not a boundary: it is occluded, not mixed, there.
      auto silhouette = [&](bool cont, int du_, int dr_) {
        const int nu = u + du_, nrow = row + dr_;
        if (cont || nu < 0 || nu >= w || nrow < 0 || nrow >= h) return false;
        const float nd = d[static_cast<size_t>(nrow) * w + nu];
        if (nd > 0) return nd > di;
        return !(depth_at(nu + du_, nrow + dr_) > 0);
      };
      if (silhouette(cup, 1, 0) || silhouette(cum, -1, 0) || silhouette(cvp, 0, row_step_v) ||
          silhouette(cvm, 0, -row_step_v)) {
        hs.flags |= kFlagBoundary;
        ++s.boundary;
      }
      out->push_back(hs);
      ++s.surfels;
    }
  }
  stats->add(s);
}

const char* grazing_name(BackprojectOptions::Grazing g) {
  return g == BackprojectOptions::Grazing::kClamp ? "clamp" : "drop";
}

bool parse_grazing(const std::string& name, BackprojectOptions::Grazing* out) {
  for (auto g : {BackprojectOptions::Grazing::kDrop, BackprojectOptions::Grazing::kClamp}) {
    if (name == grazing_name(g)) {
      *out = g;
      return true;
    }
  }
  return false;
}

}  // namespace hv
