#include "render/camera_path.h"

#include <algorithm>
#include <cmath>

namespace hv {

CameraKey look_at(double frame, const Eigen::Vector3d& position, const Eigen::Vector3d& target,
                  const Eigen::Vector3d& up) {
  const Eigen::Vector3d fwd = (target - position).normalized();
  Eigen::Vector3d right = fwd.cross(up);
  if (right.norm() < 1e-9) right = fwd.unitOrthogonal();
  right.normalize();
  const Eigen::Vector3d down = fwd.cross(right);
  Eigen::Matrix3d cam_to_world;
  cam_to_world.col(0) = right;
  cam_to_world.col(1) = down;
  cam_to_world.col(2) = fwd;
  CameraKey k;
  k.frame = frame;
  k.position = position;
  k.orientation = Eigen::Quaterniond(cam_to_world).normalized();
  return k;
}

Camera pinhole(int width, int height, double hfov_deg, const CameraKey& pose) {
  Camera c;
  c.name = "virtual";
  c.width = width;
  c.height = height;
  const double f = 0.5 * width / std::tan(0.5 * hfov_deg * M_PI / 180.0);
  c.K << f, 0, (width - 1) / 2.0, 0, f, (height - 1) / 2.0, 0, 0, 1;
  c.R = pose.orientation.toRotationMatrix().transpose();
  c.t = -c.R * pose.position;
  return c;
}

Camera CameraPath::at(double frame) const {
  Camera c = intrinsics;
  if (keys.empty()) return c;
  CameraKey k;
  if (frame <= keys.front().frame) {
    k = keys.front();
  } else if (frame >= keys.back().frame) {
    k = keys.back();
  } else {
    size_t i = 1;
    while (keys[i].frame < frame) ++i;
    const CameraKey& a = keys[i - 1];
    const CameraKey& b = keys[i];
    const double s = (frame - a.frame) / (b.frame - a.frame);
    k.position = (1 - s) * a.position + s * b.position;     // lerp
    k.orientation = a.orientation.slerp(s, b.orientation);  // slerp
  }
  c.R = k.orientation.toRotationMatrix().transpose();
  c.t = -c.R * k.position;
  return c;
}

CameraPath CameraPath::orbit(const Camera& intrinsics, const Eigen::Vector3d& centre, double radius,
                             double height, double start_deg, double end_deg, int first, int last,
                             int count) {
  CameraPath p;
  p.intrinsics = intrinsics;
  count = std::max(2, count);
  for (int i = 0; i < count; ++i) {
    const double s = static_cast<double>(i) / (count - 1);
    const double a = (start_deg + s * (end_deg - start_deg)) * M_PI / 180.0;
    const Eigen::Vector3d pos =
        centre + Eigen::Vector3d(radius * std::sin(a), height, radius * std::cos(a));
    p.keys.push_back(look_at(first + s * (last - first), pos, centre, Eigen::Vector3d(0, 1, 0)));
  }
  return p;
}

Camera frame_bounds(const Bounds4& b, int width, int height, double hfov_deg, int view_axis) {
  Eigen::Vector3d lo(b.lo[0], b.lo[1], b.lo[2]), hi(b.hi[0], b.hi[1], b.hi[2]);
  const Eigen::Vector3d ext = hi - lo, mid = 0.5 * (lo + hi);
  int thin = 0;
  for (int i = 1; i < 3; ++i) {
    if (ext[i] < ext[thin]) thin = i;
  }
  if (view_axis >= 0 && view_axis < 3) thin = view_axis;
  int ax = (thin + 1) % 3, ay = (thin + 2) % 3;  // image right and up axes
  if (view_axis == 1) std::swap(ax, ay);         // x-t slices: along the line right, time up
  const double half = 0.5 * std::max(ext[ax], ext[ay] * width / std::max(1, height));
  const double dist = 1.1 * half / std::tan(0.5 * hfov_deg * M_PI / 180.0) + 0.5 * ext[thin];
  Eigen::Vector3d pos = mid;
  pos[thin] -= dist;
  Eigen::Vector3d up = Eigen::Vector3d::Zero();
  up[ay] = 1;
  return pinhole(width, height, hfov_deg, look_at(0, pos, mid, up));
}

}  // namespace hv
