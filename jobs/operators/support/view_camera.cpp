// The camera a render step looks through (jobs/operators/support/view_camera.h).
#include "jobs/operators/support/view_camera.h"

#include "render/camera_path.h"

namespace hv {

void view_size(const JobStep& s, int fallback_width, int fallback_height, int* width, int* height) {
  *width = s.integer("width") > 0 ? static_cast<int>(s.integer("width")) : fallback_width;
  *height = s.integer("height") > 0 ? static_cast<int>(s.integer("height")) : fallback_height;
}

namespace {

Camera matrix_camera(const JobStep& s) {
  const auto& k = s.vec("K");
  const auto& p = s.vec("world_to_camera");
  Camera c;
  c.name = "matrix";
  view_size(s, kDefaultViewWidth, kDefaultViewHeight, &c.width, &c.height);
  for (int i = 0; i < 9; ++i) c.K(i / 3, i % 3) = k[i];
  for (int i = 0; i < 12; ++i) {
    if (i % 4 == 3) {
      c.t(i / 4) = p[i];
    } else {
      c.R(i / 4, i % 4) = p[i];
    }
  }
  return c;
}

}  // namespace

bool view_camera_is_fixed(const JobStep& s) { return s.text("camera") != "auto"; }

Camera view_camera(const JobStep& s, const Capture* capture, int first, int last, int frame) {
  const std::string& name = s.text("camera");
  if (name == "matrix") return matrix_camera(s);
  int w = static_cast<int>(s.integer("width")), h = static_cast<int>(s.integer("height"));
  const bool virtual_camera = name == "orbit" || name == "path";
  if (const Camera* cc = virtual_camera || !capture ? nullptr : capture->camera(name)) {
    Camera c = *cc;
    if ((w > 0 && w != c.width) || (h > 0 && h != c.height)) {  // rescale the intrinsics
      const double sx = (w > 0 ? w : c.width) / static_cast<double>(c.width);
      const double sy = (h > 0 ? h : c.height) / static_cast<double>(c.height);
      // Pixel centres sit at integers, so pixel edges at -0.5: x' = (x + 0.5) s - 0.5.
      c.K.row(0) *= sx;
      c.K.row(1) *= sy;
      c.K(0, 2) += 0.5 * sx - 0.5;
      c.K(1, 2) += 0.5 * sy - 0.5;
      c.width = w > 0 ? w : c.width;
      c.height = h > 0 ? h : c.height;
    }
    return c;
  }
  w = w > 0 ? w : kDefaultViewWidth;
  h = h > 0 ? h : kDefaultViewHeight;
  Camera intr = pinhole(w, h, s.number("fov"), CameraKey{});
  if (name == "orbit") {
    const auto& c = s.vec("orbit_centre");
    const auto& deg = s.vec("orbit_degrees");
    return CameraPath::orbit(intr, Eigen::Vector3d(c[0], c[1], c[2]), s.number("orbit_radius"),
                             s.number("orbit_height"), deg[0], deg[1], first, last)
        .at(frame);
  }
  CameraPath path;
  path.intrinsics = intr;
  for (const JobKeyframe& k : s.at("keyframes").keys) {
    path.keys.push_back(look_at(
        k.frame, Eigen::Vector3d(k.position[0], k.position[1], k.position[2]),
        Eigen::Vector3d(k.look_at[0], k.look_at[1], k.look_at[2]), Eigen::Vector3d(0, 1, 0)));
  }
  return path.at(frame);
}

}  // namespace hv
