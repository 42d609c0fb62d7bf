// Screen-space input of selection steps (jobs/src/screen_strokes.h).
#include "jobs/src/screen_strokes.h"

#include <cmath>
#include <set>

#include "render/render.h"

namespace hv {

Status check_screen_points(const JobStep& step, const std::string& option, size_t stride, const Camera& cam) {
  const auto& pts = step.vec(option);
  for (size_t i = 0; i + 1 < pts.size(); i += stride) {
    if (pts[i] < 0 || pts[i] > cam.width - 1 || pts[i + 1] < 0 || pts[i + 1] > cam.height - 1) {
      return Status::invalid_argument(step.where(option) + ": point (" + std::to_string(pts[i]) + ", " +
                                      std::to_string(pts[i + 1]) + ") is outside " + cam.name + "'s " +
                                      std::to_string(cam.width) + "x" + std::to_string(cam.height) + " image");
    }
  }
  return Status::ok();
}

Status brush_dabs(const Store& store, const JobStep& s, const std::string& option, size_t stride, int frame,
                  const Camera& cam, std::vector<BrushDab>* dabs) {
  const double fps = store.options().grid.fps;
  const double radius = s.number("radius") * store.options().units_per_metre;
  const PickDepth mode = s.text("depth") == "median" ? PickDepth::kMedian : PickDepth::kNearest;
  const auto& pts = s.vec(option);
  const std::set<int32_t>& frames = store.frames();
  int rendered = -1;
  Image z;
  for (size_t i = 0; i + 1 < pts.size(); i += stride) {
    const int f = stride == 3 ? static_cast<int>(std::lround(pts[i + 2])) : frame;
    if (f != rendered) {
      if (!frames.count(f)) {
        return Status::invalid_argument(s.where(stride == 3 ? option : "frame") + ": frame " + std::to_string(f) +
                                        " is not in the store");
      }
      std::vector<SliceSample> samples;
      HV_RETURN_IF_ERROR(read_slice(store, Hyperslice::time_range(f, f, fps), 0, &samples, nullptr));
      z = Image{};
      splat_render(samples, cam, SplatOptions{}, &z, nullptr);
      rendered = f;
    }
    const int u = static_cast<int>(std::lround(pts[i])), row = static_cast<int>(std::lround(pts[i + 1]));
    float depth = 0;
    if (!pick_depth(z, cam, u, row, radius, mode, &depth)) {
      return Status::invalid_argument(s.where(option) + ": point (" + std::to_string(u) + ", " + std::to_string(row) +
                                      ") hits no surface in " + cam.name + " at frame " + std::to_string(f));
    }
    dabs->push_back(BrushDab{pick_point(cam, u, row, depth), f});
  }
  return Status::ok();
}

std::vector<BrushDab> sphere_dabs(const std::vector<double>& v) {
  std::vector<BrushDab> d;
  for (size_t i = 0; i + 3 < v.size(); i += 4) {
    d.push_back(BrushDab{Eigen::Vector3d(v[i], v[i + 1], v[i + 2]), static_cast<int>(std::lround(v[i + 3]))});
  }
  return d;
}

}  // namespace hv
