#pragma once
// Virtual cameras for rendering: keyframed paths (position lerp, orientation slerp) and
// helpers to build poses. Plain values; thread-safe.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "store/base/status.h"
#include "store/model/camera.h"
#include "store/model/grid.h"

namespace hv {

struct CameraKey {
  double frame = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // camera -> world
};

// Pose looking from `position` at `target` (x right, y down, z forward; `up` is world up).
CameraKey look_at(double frame, const Eigen::Vector3d& position, const Eigen::Vector3d& target,
                  const Eigen::Vector3d& up);
// A pinhole camera of the given size and horizontal field of view at a pose.
Camera pinhole(int width, int height, double hfov_deg, const CameraKey& pose);

struct CameraPath {
  Camera intrinsics;            // size and K; pose ignored
  std::vector<CameraKey> keys;  // sorted by frame

  // Keys between first and last frame: lerp positions, slerp orientations; clamped
  // outside the keyed range.
  Camera at(double frame) const;
  // `count` keys on a circular arc around `centre` at `radius`, `height` above it, from
  // start_deg to end_deg (0 = +z), looking at the centre, spread over [first, last].
  static CameraPath orbit(const Camera& intrinsics, const Eigen::Vector3d& centre, double radius,
                          double height, double start_deg, double end_deg, int first, int last,
                          int count = 16);
};

// A camera that frames a 3D box, looking along `view_axis` (0, 1, 2; -1: the box's
// thinnest axis) with the next axis to the right and the one after up. For slices whose
// 3D space is not the world's, e.g. an x-t slice (view_axis 1: along the line to the
// right, time up).
Camera frame_bounds(const Bounds4& bounds, int width, int height, double hfov_deg,
                    int view_axis = -1);

}  // namespace hv
