#pragma once
// Camera: a calibrated pinhole camera with optional radial distortion. A value type of
// the data model shared by every stage (captures, virtual render cameras).
// Pose is world -> camera: X_cam = R * X_world + t. Pixel (u, v) is column u and image
// row v counted in the calibration's convention; `bottom_left_origin` says whether v
// counts rows from the bottom (MSR 3D video) or from the top (everything else).
// Plain value; const methods are thread-safe.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "store/base/status.h"

namespace hv {

struct Camera {
  std::string name;
  int width = 0;
  int height = 0;
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  double k1 = 0.0, k2 = 0.0;  // radial distortion on normalised coordinates
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  bool bottom_left_origin = false;
  // The depth's standard deviation as a fraction of the distance along the ray (0:
  // trusted): a property of the camera's depth that the store's rig records with it, so
  // the renderer spreads a sample's colour by it with or without the capture manifest.
  double depth_error = 0.0;

  Eigen::Vector3d centre() const { return -R.transpose() * t; }  // c = -R^T t
  // Calibration v for a given image row (rows always counted from the top in memory).
  double v_of_row(double row) const { return bottom_left_origin ? height - 1 - row : row; }
  double row_of_v(double v) const { return bottom_left_origin ? height - 1 - v : v; }

  // World-space direction r(u, v) = C^-1 (u, v, 1)^T with C = K R (after undistorting
  // (u, v) when k1/k2 are set). A point at depth d on the ray is x = d r + c (Sect. 2).
  Eigen::Vector3d ray(double u, double v) const;
  // Projects a world point; returns false behind the camera. (u, v) in calibration
  // convention; depth is the camera-frame z.
  bool project(const Eigen::Vector3d& x, double* u, double* v, double* depth) const;

  // Checks that the calibration is usable: positive size, invertible K with positive
  // focal lengths, R a proper rotation (R R^T = I, det R = +1) to 1e-4. `where` names
  // the manifest key in the message.
  Status validate(const std::string& where) const { return validate(where, where); }
  // The same, naming the intrinsics (size, K) by `where_k` and the pose by `where_pose`.
  Status validate(const std::string& where_k, const std::string& where_pose) const;
  std::string to_string() const;
};

// Cameras as JSON text and back (the capture rig a store records at ingest). Corruption
// naming `where` when the text is not such a list.
std::string cameras_to_json(const std::vector<Camera>& cameras);
Status cameras_from_json(const std::string& text, const std::string& where,
                         std::vector<Camera>* out);

}  // namespace hv
