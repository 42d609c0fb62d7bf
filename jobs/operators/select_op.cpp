// ops.select: the basic selection tools (paper Sect. 4.1) writing a named selection.
#include "ingest/media/mask_input.h"
#include "jobs/operators/operators.h"
#include "jobs/operators/selection_target.h"
#include "jobs/operators/support/screen_strokes.h"
#include "ops/ops.h"

namespace hv {
namespace {

class SelectOp final : public Operator {
 public:
  SelectOp() {
    using T = OptionType;
    spec_ = {
        "ops.select",
        "Set or combine a named selection with a basic tool (Sect. 4.1): marquee or lasso in a "
        "camera's view "
        "(extruded through the scene, hidden surfaces included), the 3D paintbrush (sphere centres "
        "from the "
        "rendered z-buffer), explicit spheres, or a matte painted in a capture camera (a roto mask "
        "image "
        "per frame). Changes the store; selection steps run first, in order.",
        {
            {"tool", T::kString, "marquee", "marquee, lasso, brush, spheres or mask"},
            {"camera", T::kString, "",
             "marquee/lasso/brush/mask: the capture camera the region is drawn in"},
            {"view", T::kInt, "0",
             "marquee/lasso/brush: instead of a capture camera, the number of a render step of "
             "this job (1: "
             "its first step) whose camera, at `frame`, the region is drawn in (a virtual view)"},
            {"frames", T::kVector, "[-1, -1]",
             "marquee/lasso/mask: first and last frame (-1: the job's)", false, 2},
            {"mask", T::kString, "",
             "mask: the matte's image per frame in the camera's view, {frame} / {frame:04} expand "
             "(alpha, or "
             "the first channel of an image without one)"},
            {"mask_threshold", T::kDouble, "0.5",
             "mask: inside where the matte reaches this (0-1)"},
            {"rect", T::kVector, "[0, 0, 0, 0]", "marquee: x0, y0, x1, y1 in pixels", false, 4},
            {"polygon", T::kVector, "[]", "lasso: x0, y0, x1, y1, ... (at least 3 points)"},
            {"stroke", T::kVector, "[]", "brush: screen points x0, y0, x1, y1, ..."},
            {"frame", T::kInt, "-1",
             "brush, and a region drawn in a view: the frame it is drawn on (-1: the job's first)"},
            {"radius", T::kDouble, "0.05", "brush/spheres: sphere radius, metres"},
            {"depth", T::kString, "nearest",
             "brush: sphere depth from the z-buffer: nearest or median over the footprint"},
            {"spheres", T::kVector, "[]", "spheres: x, y, z, frame, ... (scene units)"},
        }};
    const std::vector<OptionSpec> target =
        selection_target_options("the selection to create or change");
    spec_.options.insert(spec_.options.begin(), target.begin(), target.end());
  }
  OperatorPhase phase() const override { return OperatorPhase::kStoreWrite; }

  Status check_step(const JobStep& s) const override {
    const std::string& tool = s.text("tool");
    auto need = [&](const std::string& opt, bool ok, const std::string& what) {
      return ok ? Status::ok() : step_error(s, opt, what);
    };
    if (tool == "marquee") {
      const auto& r = s.vec("rect");
      HV_RETURN_IF_ERROR(need("rect", r[2] > r[0] && r[3] > r[1],
                              "a marquee needs rect = [x0, y0, x1, y1] with x1 > x0, y1 > y0"));
    } else if (tool == "lasso") {
      const auto& p = s.vec("polygon");
      HV_RETURN_IF_ERROR(need("polygon", p.size() >= 6 && p.size() % 2 == 0,
                              "a lasso needs at least 3 points [x0, y0, x1, y1, x2, y2, ...]"));
    } else if (tool == "brush") {
      const auto& p = s.vec("stroke");
      HV_RETURN_IF_ERROR(need("stroke", p.size() >= 2 && p.size() % 2 == 0,
                              "a brush needs stroke = [x0, y0, ...] (pairs)"));
      HV_RETURN_IF_ERROR(need("depth", s.text("depth") == "nearest" || s.text("depth") == "median",
                              "must be nearest or median"));
    } else if (tool == "spheres") {
      const auto& p = s.vec("spheres");
      HV_RETURN_IF_ERROR(need("spheres", !p.empty() && p.size() % 4 == 0,
                              "spheres = [x, y, z, frame, ...] (groups of 4)"));
    } else if (tool == "mask") {
      HV_RETURN_IF_ERROR(need("mask", !s.text("mask").empty(),
                              "a mask needs mask = \"roto/cam0-{frame:04}.png\""));
      const double t = s.number("mask_threshold");
      HV_RETURN_IF_ERROR(need("mask_threshold", t > 0 && t <= 1, "must be in (0, 1]"));
    } else {
      return step_error(s, "tool",
                        "must be marquee, lasso, brush, spheres or mask, not '" + tool + "'");
    }
    if (s.integer("view") != 0 && (tool == "spheres" || tool == "mask")) {
      return step_error(s, "view", "a " + tool + " is not drawn in a view (leave view out)");
    }
    if (s.integer("view") < 0)
      return step_error(s, "view", "must be 0 (a capture camera) or a render step's number");
    if (tool != "spheres" && s.integer("view") == 0 && s.text("camera").empty()) {
      return step_error(
          s, "camera",
          "a " + tool + " is drawn in a capture camera's view (camera) or a render step's (view)");
    }
    return need("radius", s.number("radius") > 0, "must be > 0");
  }

  Status check_inputs(const JobStep& s, CheckContext* ctx) const override {
    HV_RETURN_IF_ERROR(add_new_selection(s, "name", false, ctx));
    HV_RETURN_IF_ERROR(check_step_frames(s, "frames", *ctx));
    const std::string& tool = s.text("tool");
    if (tool == "spheres") return Status::ok();
    const JobStroke k = drawn_in(s, ctx->first);
    if (k.view == 0) {
      HV_RETURN_IF_ERROR(need_capture_camera(s, "camera", ctx->capture));
    } else {
      HV_RETURN_IF_ERROR(check_stroke_view(k, s.where("view"), *ctx));
    }
    if (tool ==
        "mask") {  // every frame's matte there and of the camera's size, before anything runs
      const auto& fr = s.vec("frames");
      const int a = fr[0] >= 0 ? static_cast<int>(fr[0]) : ctx->first,
                b = fr[1] >= 0 ? static_cast<int>(fr[1]) : ctx->last;
      const Status m = check_masks(s.text("mask"), a, b, *ctx->capture->camera(s.text("camera")));
      return m.is_ok() ? m : step_error(s, "mask", m.message());
    }
    const std::string option = tool == "brush" ? "stroke" : tool == "lasso" ? "polygon" : "rect";
    return check_screen_points(
        s, option, 2,
        stroke_camera(k, ctx->capture, steps_or_none(ctx->steps), ctx->first, ctx->last));
  }

  static const std::vector<JobStep>& steps_or_none(const std::vector<JobStep>* steps) {
    static const std::vector<JobStep> none;
    return steps ? *steps : none;
  }

  // Where a marquee, lasso or brush is drawn: a capture camera, or render step `view`'s
  // camera at `frame`, as a table stroke says it (jobs/operators/support/screen_strokes.h).
  static JobStroke drawn_in(const JobStep& s, int first) {
    JobStroke k;
    k.camera = s.text("camera");
    k.view = s.integer("view");
    k.frame = frame_or(s.integer("frame"), first);
    return k;
  }

  Status write_store(const JobStep& s, const WriteContext& ctx, StepReport* report) const override {
    Store* store = ctx.store;
    const double fps = store->options().grid.fps;
    const std::string& tool = s.text("tool");
    std::unique_ptr<Region> region;
    const JobStroke drawn = drawn_in(s, ctx.first);
    if (tool == "marquee" || tool == "lasso") {
      const Camera cam =
          stroke_camera(drawn, ctx.capture, steps_or_none(ctx.steps), ctx.first, ctx.last);
      const auto& fr = s.vec("frames");
      const int a = frame_or(static_cast<int64_t>(fr[0]), ctx.first),
                b = frame_or(static_cast<int64_t>(fr[1]), ctx.last);
      std::vector<Eigen::Vector2d> poly;
      if (tool == "marquee") {
        const auto& r = s.vec("rect");
        poly = {{r[0], r[1]}, {r[2], r[1]}, {r[2], r[3]}, {r[0], r[3]}};
      } else {
        const auto& p = s.vec("polygon");
        for (size_t i = 0; i + 1 < p.size(); i += 2) poly.emplace_back(p[i], p[i + 1]);
      }
      region = std::make_unique<ScreenRegion>(cam, poly, a, b, fps);
    } else if (tool == "mask") {
      const Camera& cam = *ctx.capture->camera(s.text("camera"));
      const auto& fr = s.vec("frames");
      const int a = frame_or(static_cast<int64_t>(fr[0]), ctx.first),
                b = frame_or(static_cast<int64_t>(fr[1]), ctx.last);
      std::vector<std::vector<uint64_t>> masks;
      const Status m = load_masks(s.text("mask"), a, b, cam, s.number("mask_threshold"), &masks);
      if (!m.is_ok()) return step_status(s, "mask", m);
      region = std::make_unique<MaskRegion>(cam, a, std::move(masks), fps);
    } else {
      std::vector<BrushDab> dabs;
      if (tool == "brush") {
        HV_RETURN_IF_ERROR(brush_dabs(
            *store, s, "stroke", 2, static_cast<int>(drawn.frame),
            stroke_camera(drawn, ctx.capture, steps_or_none(ctx.steps), ctx.first, ctx.last),
            &dabs));
      } else {
        dabs = sphere_dabs(s.vec("spheres"));
      }
      region = std::make_unique<SphereRegion>(
          dabs, s.number("radius") * store->options().units_per_metre, fps);
    }
    const SelectMode mode = selection_mode(s);
    SelectStats st;
    Status r =
        apply_selection(store, s.text("name"), *region, mode, &st, tile_progress(ctx, "selecting"));
    if (!r.is_ok()) return step_status(s, "name", r);
    report->samples = st.selected;
    report->tiles_read = st.tiles_visited;
    return Status::ok();
  }
};

}  // namespace

const Operator* select_operator() {
  static const SelectOp op;
  return &op;
}

}  // namespace hv
