// 4D transform options of the edit operators (jobs/src/transform_options.h).
#include "jobs/src/transform_options.h"

#include <Eigen/Geometry>
#include <cmath>

#include "jobs/src/operator.h"

namespace hv {

void add_transform_options(std::vector<OptionSpec>* o) {
  using T = OptionType;
  const std::vector<OptionSpec> specs = {
      {"translate", T::kVector, "[0, 0, 0]", "move by dx, dy, dz (scene units), applied last", false, 3},
      {"rotate", T::kVector, "[0, 0, 0]", "rotate about the pivot by these degrees about x, then y, then z", false, 3},
      {"scale", T::kVector, "[1, 1, 1]", "scale about the pivot per axis (-1 mirrors)", false, 3},
      {"pivot", T::kVector, "[0, 0, 0]", "centre of rotation, scale and space-time rotation (scene units)", false, 3},
      {"time_shift", T::kInt, "0", "move in time by this many frames (later: positive)"},
      {"time_shift_seconds", T::kDouble, "0", "move in time by this many seconds (added to time_shift)"},
      {"time_scale", T::kDouble, "1", "play at 1/time_scale speed about pivot_frame: 2 = twice as slow, 0.5 = twice "
                                      "as fast (frames repeat or drop)"},
      {"pivot_frame", T::kInt, "0", "the frame that time_scale and spacetime_degrees keep in place"},
      {"spacetime_axis", T::kString, "", "x, y or z: rotate between this space axis and time (Sect. 5: lay a "
                                         "movement out in space)"},
      {"spacetime_degrees", T::kDouble, "0", "angle of the space-time rotation"},
      {"spacetime_units", T::kDouble, "1", "scene units per second that relate time to space in that rotation"},
      {"matrix", T::kVector, "[]", "instead of all the above: a 4x5 row-major [A | b] over (x, y, z, t seconds)"},
  };
  o->insert(o->end(), specs.begin(), specs.end());
}

Status check_transform_options(const JobStep& s) {
  const auto& m = s.vec("matrix");
  if (!m.empty() && m.size() != 20) return step_error(s, "matrix", "a 4x5 [A | b] has 20 numbers, not " + std::to_string(m.size()));
  const std::string& axis = s.text("spacetime_axis");
  if (!axis.empty() && axis != "x" && axis != "y" && axis != "z") {
    return step_error(s, "spacetime_axis", "must be x, y or z, not '" + axis + "'");
  }
  if (axis.empty() && s.number("spacetime_degrees") != 0) {
    return step_error(s, "spacetime_axis", "spacetime_degrees needs spacetime_axis = \"x\", \"y\" or \"z\"");
  }
  if (!(s.number("spacetime_units") > 0)) return step_error(s, "spacetime_units", "must be > 0");
  if (!(s.number("time_scale") > 0)) return step_error(s, "time_scale", "must be > 0");
  for (double v : s.vec("scale")) {
    if (v == 0) return step_error(s, "scale", "a scale of 0 flattens the selection; use -1 to mirror");
  }
  if (!transform_of(s, 25).invertible()) return step_error(s, m.empty() ? "scale" : "matrix", "the map is not invertible");
  return Status::ok();
}

Affine4 transform_of(const JobStep& s, double fps) {
  Affine4 out;
  const auto& m = s.vec("matrix");
  if (!m.empty()) {
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) out.A(r, c) = m[r * 5 + c];
      out.b[r] = m[r * 5 + 4];
    }
    return out;
  }
  const auto& sc = s.vec("scale");
  const auto& rot = s.vec("rotate");
  const auto& pv = s.vec("pivot");
  const auto& tr = s.vec("translate");
  constexpr double kDeg = M_PI / 180.0;
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(rot[2] * kDeg, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(rot[1] * kDeg, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(rot[0] * kDeg, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  const Eigen::Vector4d pivot(pv[0], pv[1], pv[2], static_cast<double>(s.integer("pivot_frame")) / fps);
  // About the pivot: scale, rotate, then the space-time rotation and the time scale.
  Eigen::Matrix4d L = Eigen::Matrix4d::Identity();
  L.topLeftCorner<3, 3>() = R * Eigen::Vector3d(sc[0], sc[1], sc[2]).asDiagonal();
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T(3, 3) = s.number("time_scale");
  L = T * L;
  const std::string& axis = s.text("spacetime_axis");
  if (!axis.empty()) {
    // A rotation in the (axis, u t) plane, u = spacetime_units: x' = c x - s u t, u t' = s x + c t u.
    const int a = axis == "x" ? 0 : axis == "y" ? 1 : 2;
    const double th = s.number("spacetime_degrees") * kDeg, u = s.number("spacetime_units");
    Eigen::Matrix4d G = Eigen::Matrix4d::Identity();
    G(a, a) = std::cos(th);
    G(a, 3) = -std::sin(th) * u;
    G(3, a) = std::sin(th) / u;
    G(3, 3) = std::cos(th);
    L = G * L;
  }
  out.A = L;
  out.b = pivot - L * pivot;
  out.b += Eigen::Vector4d(tr[0], tr[1], tr[2],
                           static_cast<double>(s.integer("time_shift")) / fps + s.number("time_shift_seconds"));
  return out;
}

}  // namespace hv
