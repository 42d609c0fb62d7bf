// 4D transform options of the edit operators (jobs/operators/support/transform_options.h).
#include "jobs/operators/support/transform_options.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <memory>

#include "jobs/src/operator.h"

namespace hv {

void add_transform_options(std::vector<OptionSpec>* o) {
  using T = OptionType;
  const std::vector<OptionSpec> specs = {
      {"translate", T::kVector, "[0, 0, 0]", "move by dx, dy, dz (scene units), applied last",
       false, 3},
      {"rotate", T::kVector, "[0, 0, 0]",
       "rotate about the pivot by these degrees about x, then y, then z", false, 3},
      {"scale", T::kVector, "[1, 1, 1]", "scale about the pivot per axis (-1 mirrors)", false, 3},
      {"pivot", T::kVector, "[0, 0, 0]",
       "centre of rotation, scale and space-time rotation (scene units)", false, 3},
      {"time_shift", T::kInt, "0", "move in time by this many frames (later: positive)"},
      {"time_shift_seconds", T::kDouble, "0",
       "move in time by this many seconds (added to time_shift)"},
      {"time_scale", T::kDouble, "1",
       "play at 1/time_scale speed about pivot_frame: 2 = twice as slow, 0.5 = twice "
       "as fast (frames repeat or drop)"},
      {"pivot_frame", T::kInt, "0",
       "the frame that time_scale and spacetime_degrees keep in place"},
      {"spacetime_axis", T::kString, "",
       "x, y or z: rotate between this space axis and time (Sect. 5: lay a "
       "movement out in space)"},
      {"spacetime_degrees", T::kDouble, "0", "angle of the space-time rotation"},
      {"spacetime_units", T::kDouble, "1",
       "scene units per second that relate time to space in that rotation"},
      {"matrix", T::kVector, "[]",
       "instead of all the above: a 4x5 row-major [A | b] over (x, y, z, t seconds)"},
      {"keyframes", T::kVector, "[]",
       "animation after the map: frame, dx, dy, dz, spin_degrees, ... (groups of 5, "
       "output frames): a path and a spin about spin_axis through the moved pivot"},
      {"spin_axis", T::kVector, "[0, 1, 0]", "keyframes: the axis of the spin", false, 3},
      {"interpolation", T::kString, "smooth", "keyframes: linear, or smooth (Catmull-Rom)"},
      {"follow", T::kString, "",
       "a selection whose per-frame centroid the moved samples' centroid follows (plus "
       "translate and keyframes): e.g. an object along a juggled ball's path"},
  };
  o->insert(o->end(), specs.begin(), specs.end());
}

Status check_transform_options(const JobStep& s) {
  const auto& m = s.vec("matrix");
  if (!m.empty() && m.size() != 20)
    return step_error(s, "matrix", "a 4x5 [A | b] has 20 numbers, not " + std::to_string(m.size()));
  const std::string& axis = s.text("spacetime_axis");
  if (!axis.empty() && axis != "x" && axis != "y" && axis != "z") {
    return step_error(s, "spacetime_axis", "must be x, y or z, not '" + axis + "'");
  }
  if (axis.empty() && s.number("spacetime_degrees") != 0) {
    return step_error(s, "spacetime_axis",
                      "spacetime_degrees needs spacetime_axis = \"x\", \"y\" or \"z\"");
  }
  if (!(s.number("spacetime_units") > 0)) return step_error(s, "spacetime_units", "must be > 0");
  if (!(s.number("time_scale") > 0)) return step_error(s, "time_scale", "must be > 0");
  for (double v : s.vec("scale")) {
    if (v == 0)
      return step_error(s, "scale", "a scale of 0 flattens the selection; use -1 to mirror");
  }
  const auto& k = s.vec("keyframes");
  if (k.size() % 5 != 0)
    return step_error(s, "keyframes",
                      "keyframes are frame, dx, dy, dz, spin_degrees, ... (groups of 5)");
  for (size_t i = 5; i < k.size(); i += 5) {
    if (!(k[i] > k[i - 5])) return step_error(s, "keyframes", "keyframe frames must increase");
  }
  if (s.text("interpolation") != "linear" && s.text("interpolation") != "smooth") {
    return step_error(s, "interpolation",
                      "must be linear or smooth, not '" + s.text("interpolation") + "'");
  }
  if (Eigen::Vector3d(s.vec("spin_axis")[0], s.vec("spin_axis")[1], s.vec("spin_axis")[2]).norm() ==
      0) {
    return step_error(s, "spin_axis", "must not be zero");
  }
  if (!transform_of(s, 25).invertible())
    return step_error(s, m.empty() ? "scale" : "matrix", "the map is not invertible");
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
  const Eigen::Vector4d pivot(pv[0], pv[1], pv[2],
                              static_cast<double>(s.integer("pivot_frame")) / fps);
  // About the pivot: scale, rotate, then the space-time rotation and the time scale.
  Eigen::Matrix4d L = Eigen::Matrix4d::Identity();
  L.topLeftCorner<3, 3>() = R * Eigen::Vector3d(sc[0], sc[1], sc[2]).asDiagonal();
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T(3, 3) = s.number("time_scale");
  L = T * L;
  const std::string& axis = s.text("spacetime_axis");
  if (!axis.empty()) {
    // A rotation in the (axis, u t) plane, u = spacetime_units: x' = c x - s u t, u t' = s x + c t
    // u.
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
  out.b += Eigen::Vector4d(
      tr[0], tr[1], tr[2],
      static_cast<double>(s.integer("time_shift")) / fps + s.number("time_shift_seconds"));
  return out;
}

}  // namespace hv

namespace hv {
namespace {

// Values at increasing keys, interpolated linearly or by Catmull-Rom (ends held).
class Track {
 public:
  Track(std::vector<double> keys, std::vector<Eigen::Vector4d> values, bool smooth)
      : keys_(std::move(keys)), values_(std::move(values)), smooth_(smooth) {}
  Eigen::Vector4d at(double x) const {
    if (x <= keys_.front()) return values_.front();
    if (x >= keys_.back()) return values_.back();
    const size_t i = std::upper_bound(keys_.begin(), keys_.end(), x) - keys_.begin() - 1;
    const double u = (x - keys_[i]) / (keys_[i + 1] - keys_[i]);
    const Eigen::Vector4d& p1 = values_[i];
    const Eigen::Vector4d& p2 = values_[i + 1];
    if (!smooth_) return p1 + u * (p2 - p1);
    const Eigen::Vector4d& p0 = i > 0 ? values_[i - 1] : p1;
    const Eigen::Vector4d& p3 = i + 2 < values_.size() ? values_[i + 2] : p2;
    // Uniform Catmull-Rom through p1 (u = 0) and p2 (u = 1).
    return 0.5 * ((2 * p1) + (-p0 + p2) * u + (2 * p0 - 5 * p1 + 4 * p2 - p3) * u * u +
                  (-p0 + 3 * p1 - 3 * p2 + p3) * u * u * u);
  }

 private:
  std::vector<double> keys_;
  std::vector<Eigen::Vector4d> values_;
  bool smooth_;
};

// A per-frame centroid held at the nearest frame where there is none.
Eigen::Vector3d nearest(const std::map<int64_t, Eigen::Vector3d>& m, int64_t f) {
  auto it = m.lower_bound(f);
  if (it == m.end()) return std::prev(it)->second;
  if (it->first == f || it == m.begin()) return it->second;
  auto before = std::prev(it);
  return f - before->first <= it->first - f ? before->second : it->second;
}

}  // namespace

Status animation_of(const JobStep& s, const Store& store, const Affine4& base,
                    std::function<Affine4(int64_t)>* out) {
  *out = nullptr;
  const auto& k = s.vec("keyframes");
  const std::string& follow = s.text("follow");
  if (k.empty() && follow.empty()) return Status::ok();
  const double fps = store.options().grid.fps;
  std::shared_ptr<Track> track;
  if (!k.empty()) {
    std::vector<double> keys;
    std::vector<Eigen::Vector4d> values;
    for (size_t i = 0; i + 4 < k.size(); i += 5) {
      keys.push_back(k[i]);
      values.emplace_back(k[i + 1], k[i + 2], k[i + 3], k[i + 4]);
    }
    track = std::make_shared<Track>(keys, values, s.text("interpolation") == "smooth");
  }
  // follow: the followed centroid at output frame g minus where the map puts the moved
  // selection's own centroid at g.
  auto followed = std::make_shared<std::map<int64_t, Eigen::Vector3d>>();
  auto own = std::make_shared<std::map<int64_t, Eigen::Vector3d>>();
  if (!follow.empty()) {
    Status r = selection_centroids(store, follow, followed.get());
    if (!r.is_ok()) return step_error(s, "follow", r.message());
    if (followed->empty())
      return step_error(s, "follow", "selection '" + follow + "' holds no samples");
    std::map<int64_t, Eigen::Vector3d> self;
    r = selection_centroids(store, s.text("selection"), &self);
    if (!r.is_ok()) return step_error(s, "selection", r.message());
    if (self.empty())
      return step_error(s, "selection", "selection '" + s.text("selection") + "' holds no samples");
    for (const auto& [f, c] : self) {
      const Eigen::Vector4d q = base.A * Eigen::Vector4d(c[0], c[1], c[2], f / fps) + base.b;
      (*own)[static_cast<int64_t>(std::llround(q[3] * fps))] = q.head<3>();
    }
  }
  const auto& pv = s.vec("pivot");
  const Eigen::Vector4d moved_pivot = base.A * Eigen::Vector4d(pv[0], pv[1], pv[2], 0) + base.b;
  const Eigen::Vector3d axis =
      Eigen::Vector3d(s.vec("spin_axis")[0], s.vec("spin_axis")[1], s.vec("spin_axis")[2])
          .normalized();
  *out = [=](int64_t g) {
    Eigen::Vector3d t = Eigen::Vector3d::Zero();
    double spin = 0;
    if (track) {
      const Eigen::Vector4d v = track->at(static_cast<double>(g));
      t = v.head<3>();
      spin = v[3];
    }
    if (!followed->empty()) t += nearest(*followed, g) - nearest(*own, g);
    // Spin about the axis through the moved pivot, then the path: x' = R (x - c) + c + t.
    const Eigen::Matrix3d R = Eigen::AngleAxisd(spin * M_PI / 180.0, axis).toRotationMatrix();
    const Eigen::Vector3d c = moved_pivot.head<3>();
    Affine4 a;
    a.A.topLeftCorner<3, 3>() = R;
    a.b.head<3>() = c - R * c + t;
    return a;
  };
  return Status::ok();
}

}  // namespace hv
