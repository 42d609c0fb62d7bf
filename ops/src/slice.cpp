#include "ops/slice.h"

#include <Eigen/Geometry>
#include <cmath>
#include <sstream>

namespace hv {
namespace {

Eigen::Vector4d spacetime(const Hypersurfel& s, double time_scale) {
  return Eigen::Vector4d(s.position[0], s.position[1], s.position[2], time_scale * s.t);
}

// Orthonormal rows (e1, e2, e3, n) completing n by Gram-Schmidt over the axes x, y, z, t.
Eigen::Matrix4d frame_for(const Eigen::Vector4d& n) {
  Eigen::Matrix4d R;
  R.row(3) = n.transpose();
  int row = 0;
  for (int axis = 0; axis < 4 && row < 3; ++axis) {
    Eigen::Vector4d e = Eigen::Vector4d::Unit(axis);
    e -= e.dot(n) * n;
    for (int k = 0; k < row; ++k) e -= e.dot(R.row(k).transpose()) * R.row(k).transpose();
    if (e.norm() < 1e-6) continue;
    R.row(row++) = e.normalized().transpose();
  }
  return R;
}

// What a sample carries into its slice sample unchanged.
void copy_attributes(const Hypersurfel& s, SliceSample* out) {
  out->flags = s.flags;
  out->camera = s.camera;
  out->label = s.label;
  out->selection = s.selection;
  out->object = s.object;
  out->time = s.t;
}

}  // namespace

Hyperslice Hyperslice::time_range(int first, int last, double fps) {
  Hyperslice h;
  // Centre plane half-way between in and out points, thick enough to hold both ends
  // (plus half a frame so rounding never drops an end frame).
  h.d = 0.5 * (first + last) / fps;
  h.thickness = 0.5 * (last - first) / fps + 0.25 / fps;
  return h;
}

Result<Hyperslice> Hyperslice::hyperplane(const Eigen::Vector4d& n, double d, double thickness,
                                          double time_scale) {
  if (!(n.norm() > 1e-9) || !n.allFinite())
    return Status::invalid_argument("slice normal must be non-zero");
  if (!(thickness >= 0)) return Status::invalid_argument("slice thickness must be >= 0");
  if (!(time_scale > 0)) return Status::invalid_argument("time_scale must be > 0");
  Hyperslice h;
  const double len = n.norm();
  h.n = n / len;
  h.d = d / len;
  h.thickness = thickness;
  h.time_scale = time_scale;
  h.R = frame_for(h.n);
  return h;
}

Result<Hyperslice> Hyperslice::from_screen_line(const Camera& cam, const Eigen::Vector2d& a,
                                                const Eigen::Vector2d& b, double thickness,
                                                double time_scale) {
  if ((a - b).norm() < 1.0)
    return Status::invalid_argument("the slice line must be at least one pixel long");
  if (!(time_scale > 0)) return Status::invalid_argument("time_scale must be > 0");
  const Eigen::Vector3d c = cam.centre();
  const Eigen::Vector3d ra = cam.ray(a.x(), cam.v_of_row(a.y())).normalized();
  const Eigen::Vector3d rb = cam.ray(b.x(), cam.v_of_row(b.y())).normalized();
  Eigen::Vector3d n3 = ra.cross(rb);  // t1: in the image plane, orthogonal to the line
  if (n3.norm() < 1e-12) return Status::invalid_argument("the slice line's end points coincide");
  n3.normalize();
  const Eigen::Vector3d along = (rb - ra).normalized();       // t3: along the line
  const Eigen::Vector3d into = n3.cross(along).normalized();  // t2: into the view
  Hyperslice h;
  h.n = Eigen::Vector4d(n3.x(), n3.y(), n3.z(), 0);
  h.d = n3.dot(c);  // the plane holds the camera centre and both rays
  h.thickness = thickness;
  h.time_scale = time_scale;
  h.R.row(0) << along.x(), along.y(), along.z(), 0;
  h.R.row(1) << (into.dot(ra) < 0 ? -into : into).transpose(), 0;
  h.R.row(2) << 0, 0, 0, 1;  // t4: time
  h.R.row(3) = h.n.transpose();
  h.origin = Eigen::Vector4d(c.x(), c.y(), c.z(), 0);
  return h;
}

bool Hyperslice::contains(const Hypersurfel& s) const {
  return std::abs(n.dot(spacetime(s, time_scale)) - d) <= thickness;  // Eq. (3)
}

bool Hyperslice::time_bounds(double* t0, double* t1) const {
  if (n.head<3>().squaredNorm() != 0 || n[3] == 0) return false;
  // Eq. (3) with n = (0, 0, 0, n_t): |n_t s t - d| <= dd.
  const double a = (d - thickness) / (n[3] * time_scale), b = (d + thickness) / (n[3] * time_scale);
  *t0 = std::min(a, b);
  *t1 = std::max(a, b);
  return true;
}

bool Hyperslice::intersects(const Bounds4& b) const {
  if (b.empty()) return false;
  // Range of n . p over the box: sum of per-axis extremes.
  double lo = 0, hi = 0;
  for (int i = 0; i < 4; ++i) {
    const double scale = i == 3 ? time_scale : 1.0;
    const double p = n[i] * b.lo[i] * scale, q = n[i] * b.hi[i] * scale;
    lo += std::min(p, q);
    hi += std::max(p, q);
  }
  return lo - d <= thickness && hi - d >= -thickness;
}

void Hyperslice::project(const Hypersurfel& s, double dt, SliceSample* out) const {
  const Eigen::Vector4d q = R * (spacetime(s, time_scale) - origin);
  Eigen::Matrix<double, 4, 3> T;  // t1, t2, t4 as columns (t3 = 0)
  T.col(0) << s.t1[0], s.t1[1], s.t1[2], 0;
  T.col(1) << s.t2[0], s.t2[1], s.t2[2], 0;
  T.col(2) << 0, 0, 0, time_scale * dt;
  const Eigen::Matrix<double, 3, 3> PT = (R * T).topRows<3>();  // P R (t1 t2 t4)
  const Eigen::Matrix3d V = PT * PT.transpose();                // V' = P R V R^T P^T
  const Eigen::Vector3d nr =
      (R * Eigen::Vector4d(s.normal[0], s.normal[1], s.normal[2], 0)).head<3>();
  for (int i = 0; i < 3; ++i) {
    out->position[i] = static_cast<float>(q[i]);
    out->normal[i] = static_cast<float>(nr[i]);
    out->colour[i] = s.colour[i];
  }
  out->cov[0] = static_cast<float>(V(0, 0));
  out->cov[1] = static_cast<float>(V(0, 1));
  out->cov[2] = static_cast<float>(V(0, 2));
  out->cov[3] = static_cast<float>(V(1, 1));
  out->cov[4] = static_cast<float>(V(1, 2));
  out->cov[5] = static_cast<float>(V(2, 2));
  copy_attributes(s, out);
}

bool Hyperslice::is_world_time_slice() const {
  return n == Eigen::Vector4d(0, 0, 0, 1) && R == Eigen::Matrix4d::Identity() && origin.isZero(0);
}

void Hyperslice::project_in_time(const Hypersurfel& s, SliceSample* out) const {
  // project() with R = I and no origin: P R p is the position; P R (t1 t2 t4) holds t1
  // and t2 (t4 is along time, which P drops), so V' = t1 t1^T + t2 t2^T, summed in the
  // same order, in double, as the general product.
  for (int i = 0; i < 3; ++i) {
    out->position[i] = s.position[i];
    out->normal[i] = s.normal[i];
    out->colour[i] = s.colour[i];
  }
  auto v = [&](int i, int j) {
    return static_cast<float>(double(s.t1[i]) * s.t1[j] + double(s.t2[i]) * s.t2[j]);
  };
  out->cov[0] = v(0, 0);
  out->cov[1] = v(0, 1);
  out->cov[2] = v(0, 2);
  out->cov[3] = v(1, 1);
  out->cov[4] = v(1, 2);
  out->cov[5] = v(2, 2);
  copy_attributes(s, out);
}

std::string Hyperslice::to_string() const {
  std::ostringstream o;
  o << "Hyperslice{n=(" << n.transpose() << ") d=" << d << " dd=" << thickness
    << " s=" << time_scale << "}";
  return o.str();
}

}  // namespace hv
