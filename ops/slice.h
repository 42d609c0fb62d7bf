#pragma once
// Hyperslicing (paper Sect. 3.1): the hypersurfels within distance dd of a hyperplane
// n . p = d of spacetime, rotated into the hyperplane's frame and projected to 3D.
//
// Spacetime points are p = (x, y, z, s t) with s = time_scale (scene units per second),
// so that one metric measures space and time. R has the orthonormal rows (e1, e2, e3, n):
// e1..e3 span the hyperplane and n is its normal (the paper's t1 = n, listed last here so
// that the parallel projection P simply drops the 4th coordinate). A sample maps to
// p' = P R p and its 4D Gaussian V = t1 t1^T + t2 t2^T + t4 t4^T (t4 = (0, 0, 0, s dt))
// to V' = P R V R^T P^T. For a time slice (n = (0,0,0,1)) R is the identity and p' is
// the sample's world position.
// Plain values; thread-safe.

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "store/base/status.h"
#include "store/model/camera.h"
#include "store/model/grid.h"
#include "store/model/hypersurfel.h"

namespace hv {

// One sample of a slice, ready to splat: a 3D Gaussian with colour.
struct SliceSample {
  float position[3];  // p' = P R p
  float cov[6];       // V' (symmetric 3x3): xx, xy, xz, yy, yz, zz
  float normal[3];    // spatial normal rotated by R (meaningful for time slices)
  uint8_t colour[3];
  uint8_t flags;
  uint16_t camera;  // capture camera of the sample (view-dependent texturing)
  uint32_t label;
  uint32_t selection;
  uint32_t object;  // edited object (Hypersurfel::object)
  float time;       // the sample's t, seconds
};

struct Hyperslice {
  Eigen::Vector4d n = Eigen::Vector4d(0, 0, 0, 1);   // unit normal in scaled spacetime
  double d = 0;                                      // offset: n . p = d
  double thickness = 0;                              // dd of Eq. (3)
  double time_scale = 1.0;                           // s: scene units per second
  Eigen::Matrix4d R = Eigen::Matrix4d::Identity();   // rows e1, e2, e3, n
  Eigen::Vector4d origin = Eigen::Vector4d::Zero();  // subtracted before R (keeps p' small)

  // The frames [first, last] of a store with this fps: a time slice with in/out points.
  static Hyperslice time_range(int first_frame, int last_frame, double fps);
  // Any hyperplane; R is completed from n by Gram-Schmidt on the axes.
  static Result<Hyperslice> hyperplane(const Eigen::Vector4d& n, double d, double thickness,
                                       double time_scale);
  // Sect. 3.2 / Fig. 5: a line drawn from screen point a to b in `camera`'s view of a time
  // slice. The new slice's normal is spatial, orthogonal to the plane through the camera
  // centre and the line; its frame is e1 = along the line, e2 = into the view, e3 = time.
  static Result<Hyperslice> from_screen_line(const Camera& camera, const Eigen::Vector2d& a,
                                             const Eigen::Vector2d& b, double thickness,
                                             double time_scale);

  // Eq. (3): |n . p - d| <= dd.
  bool contains(const Hypersurfel& s) const;
  // Whether a 4D box can hold samples of the slice (tile culling).
  bool intersects(const Bounds4& b) const;
  // For a slice whose normal has no spatial part (a time slice), the times [t0, t1] in
  // seconds that it holds; false for any other slice.
  bool time_bounds(double* t0, double* t1) const;
  // p' = P R p and V' = P R V R^T P^T for one sample (dt = 1 / fps).
  void project(const Hypersurfel& s, double dt, SliceSample* out) const;
  // A time slice seen in the world's own frame (n = (0, 0, 0, 1), R = I, no origin), as
  // time_range() makes: contains() and project() then reduce to a time test and copies
  // (contains_in_time, project_in_time: the same results, bit for bit).
  bool is_world_time_slice() const;
  bool contains_in_time(const Hypersurfel& s) const {
    return std::abs(time_scale * static_cast<double>(s.t) - d) <=
           thickness;  // Eq. (3), n = (0, 0, 0, 1)
  }
  void project_in_time(const Hypersurfel& s, SliceSample* out) const;
  std::string to_string() const;
};

}  // namespace hv
