#include "store/model/camera.h"

#include <Eigen/LU>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

namespace hv {

Eigen::Vector3d Camera::ray(double u, double v) const {
  Eigen::Vector3d n = K.inverse() * Eigen::Vector3d(u, v, 1.0);
  if (k1 != 0.0 || k2 != 0.0) {
    // Invert x_d = x (1 + k1 r^2 + k2 r^4) by fixed-point iteration (converges for the
    // mild distortion of calibrated depth cameras).
    const double xd = n.x() / n.z(), yd = n.y() / n.z();
    double x = xd, y = yd;
    for (int i = 0; i < 20; ++i) {
      const double r2 = x * x + y * y;
      const double f = 1.0 + k1 * r2 + k2 * r2 * r2;
      x = xd / f;
      y = yd / f;
    }
    n = Eigen::Vector3d(x, y, 1.0);
  }
  return R.transpose() * n;
}

bool Camera::project(const Eigen::Vector3d& x, double* u, double* v, double* depth) const {
  Eigen::Vector3d c = R * x + t;
  if (c.z() <= 0) return false;
  double xn = c.x() / c.z(), yn = c.y() / c.z();
  if (k1 != 0.0 || k2 != 0.0) {
    const double r2 = xn * xn + yn * yn;
    const double f = 1.0 + k1 * r2 + k2 * r2 * r2;
    xn *= f;
    yn *= f;
  }
  Eigen::Vector3d p = K * Eigen::Vector3d(xn, yn, 1.0);
  *u = p.x() / p.z();
  *v = p.y() / p.z();
  *depth = c.z();
  return true;
}

Status Camera::validate(const std::string& where, const std::string& where_pose) const {
  if (width <= 0 || height <= 0) {
    return Status::invalid_argument(where + ": image size must be positive (got " +
                                    std::to_string(width) + "x" + std::to_string(height) + ")");
  }
  if (!K.allFinite())
    return Status::invalid_argument(where + ": calibration holds a non-finite number");
  if (!R.allFinite() || !t.allFinite()) {
    return Status::invalid_argument(where_pose + ": calibration holds a non-finite number");
  }
  if (!(K(0, 0) > 0) || !(K(1, 1) > 0) || std::abs(K.determinant()) < 1e-12 ||
      K.row(2) != Eigen::RowVector3d(0, 0, 1)) {
    return Status::invalid_argument(where +
                                    ".K: intrinsic matrix is singular or malformed "
                                    "(need fx, fy > 0 and last row 0 0 1)");
  }
  const double orth = (R * R.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  const double det = R.determinant();
  if (orth > 1e-4 || std::abs(det - 1.0) > 1e-4) {
    std::ostringstream o;
    o << where_pose << ": pose rotation is not a rotation (|R R^T - I| = " << orth
      << ", det R = " << det << ")";
    return Status::invalid_argument(o.str());
  }
  return Status::ok();
}

std::string Camera::to_string() const {
  std::ostringstream o;
  const Eigen::Vector3d c = centre();
  o << "Camera{" << name << " " << width << "x" << height << " f=(" << K(0, 0) << "," << K(1, 1)
    << ") c=(" << c.x() << "," << c.y() << "," << c.z() << ")"
    << (bottom_left_origin ? " origin=bottom-left" : "") << "}";
  return o.str();
}

}  // namespace hv

namespace hv {

std::string cameras_to_json(const std::vector<Camera>& cameras) {
  nlohmann::json a = nlohmann::json::array();
  for (const Camera& c : cameras) {
    std::vector<double> K(c.K.data(), c.K.data() + 9),
        R(c.R.data(), c.R.data() + 9);  // column-major
    a.push_back({{"name", c.name},
                 {"width", c.width},
                 {"height", c.height},
                 {"K", K},
                 {"k1", c.k1},
                 {"k2", c.k2},
                 {"R", R},
                 {"t", {c.t[0], c.t[1], c.t[2]}},
                 {"bottom_left_origin", c.bottom_left_origin}});
    if (c.depth_error > 0) a.back()["depth_error"] = c.depth_error;  // absent: 0 (older stores)
  }
  return a.dump();
}

Status cameras_from_json(const std::string& text, const std::string& where,
                         std::vector<Camera>* out) {
  out->clear();
  const nlohmann::json a = nlohmann::json::parse(text, nullptr, false);
  try {
    if (!a.is_array()) throw std::runtime_error("not an array");
    for (const nlohmann::json& j : a) {
      Camera c;
      c.name = j.at("name").get<std::string>();
      c.width = j.at("width").get<int>();
      c.height = j.at("height").get<int>();
      const auto K = j.at("K").get<std::vector<double>>();
      const auto R = j.at("R").get<std::vector<double>>();
      const auto t = j.at("t").get<std::vector<double>>();
      if (K.size() != 9 || R.size() != 9 || t.size() != 3)
        throw std::runtime_error("bad matrix size");
      for (int i = 0; i < 9; ++i) {
        c.K.data()[i] = K[i];
        c.R.data()[i] = R[i];
      }
      c.t = Eigen::Vector3d(t[0], t[1], t[2]);
      c.k1 = j.at("k1").get<double>();
      c.k2 = j.at("k2").get<double>();
      c.bottom_left_origin = j.at("bottom_left_origin").get<bool>();
      c.depth_error = j.value("depth_error", 0.0);
      if (!(c.depth_error >= 0)) throw std::runtime_error("depth_error is negative");
      out->push_back(std::move(c));
    }
  } catch (const std::exception& e) {
    out->clear();
    return Status::corruption(where + ": the recorded capture rig is damaged: " + e.what());
  }
  return Status::ok();
}

}  // namespace hv
