// ops.slice: the hyperslice later steps work on (paper Sect. 3.1, Eq. 3; Sect. 3.2).
#include "jobs/operators/operators.h"

namespace hv {
namespace {

class SliceOp final : public Operator {
 public:
  SliceOp() {
    using T = OptionType;
    spec_ = {
        "ops.slice",
        "Set the current hyperslice (paper Sect. 3.1, Eq. 3). Later render and export steps use "
        "it.",
        {
            {"kind", T::kString, "time",
             "time: one slice per output frame; hyperplane: n.p = d; line: the "
             "oblique slice of a line drawn in a camera's view (Sect. 3.2)"},
            {"in", T::kInt, "0",
             "time: first frame of the slice, relative to the output frame (in point)"},
            {"out", T::kInt, "0",
             "time: last frame of the slice, relative to the output frame (out point)"},
            {"normal", T::kVector, "[0, 0, 0, 1]", "hyperplane: 4D normal n over (x, y, z, s t)",
             false, 4},
            {"offset", T::kDouble, "0", "hyperplane: offset d"},
            {"thickness", T::kDouble, "0.02",
             "hyperplane/line: half-thickness dd of the slab, scene units"},
            {"time_scale", T::kDouble, "1", "hyperplane/line: s, scene units per second of time"},
            {"camera", T::kString, "", "line: capture camera whose view the line is drawn in"},
            {"from", T::kVector, "[0, 0]", "line: first screen point (column, row)", false, 2},
            {"to", T::kVector, "[0, 0]", "line: second screen point (column, row)", false, 2},
        }};
  }
  OperatorPhase phase() const override { return OperatorPhase::kSlice; }

  Status check_step(const JobStep& s) const override {
    const std::string& kind = s.text("kind");
    if (kind != "time" && kind != "hyperplane" && kind != "line") {
      return Status::invalid_argument(
          s.at("kind").loc.to_string() + ": step " + std::to_string(s.index + 1) +
          " (ops.slice) option 'kind' must be time, hyperplane or line, not '" + kind + "'");
    }
    if (s.integer("out") < s.integer("in")) return step_error(s, "out", "out must be >= in");
    if (s.number("thickness") < 0) return step_error(s, "thickness", "must be >= 0");
    if (kind == "line" && s.text("camera").empty()) {
      return step_error(s, "camera", "a line slice needs the camera it is drawn in");
    }
    if (kind == "hyperplane") {
      auto r = Hyperslice::hyperplane(normal(s), s.number("offset"), s.number("thickness"),
                                      s.number("time_scale"));
      if (!r.is_ok()) return step_error(s, "normal", r.status().message());
    }
    return Status::ok();
  }

  Status check_inputs(const JobStep& s, CheckContext* ctx) const override {
    if (s.text("kind") != "line") return Status::ok();
    HV_RETURN_IF_ERROR(need_capture_camera(s, "camera", ctx->capture));
    auto r = line_slice(s, *ctx->capture->camera(s.text("camera")));
    return r.is_ok() ? Status::ok() : step_error(s, "from", r.status().message());
  }

  bool per_frame(const JobStep& s) const override { return s.text("kind") == "time"; }

  Hyperslice slice(const JobStep& s, int frame, double fps, const Capture* capture) const override {
    const std::string& kind = s.text("kind");
    if (kind == "time") {
      return Hyperslice::time_range(frame + static_cast<int>(s.integer("in")),
                                    frame + static_cast<int>(s.integer("out")), fps);
    }
    if (kind == "hyperplane") {
      return Hyperslice::hyperplane(normal(s), s.number("offset"), s.number("thickness"),
                                    s.number("time_scale"))
          .value();
    }
    return line_slice(s, *capture->camera(s.text("camera"))).value();
  }

 private:
  static Eigen::Vector4d normal(const JobStep& s) {
    const auto& n = s.vec("normal");
    return Eigen::Vector4d(n[0], n[1], n[2], n[3]);
  }
  static Result<Hyperslice> line_slice(const JobStep& s, const Camera& cam) {
    const auto& a = s.vec("from");
    const auto& b = s.vec("to");
    return Hyperslice::from_screen_line(cam, Eigen::Vector2d(a[0], a[1]),
                                        Eigen::Vector2d(b[0], b[1]), s.number("thickness"),
                                        s.number("time_scale"));
  }
};

}  // namespace

const Operator* slice_operator() {
  static const SliceOp op;
  return &op;
}

}  // namespace hv
