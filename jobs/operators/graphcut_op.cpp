// ops.select.graphcut: 4D graph-cut object selection (paper Sect. 4.2-4.4).
#include "jobs/operators/operators.h"
#include "jobs/src/option_binding.h"
#include "jobs/src/screen_strokes.h"
#include "ops/ops.h"
#include "store/log.h"

namespace hv {
namespace {

class GraphCutOp final : public Operator {
 public:
  GraphCutOp() {
    using T = OptionType;
    cut_.number("r_intra", &GraphCutOptions::r_intra, "intra-frame arc radius r_I, metres")
        .number("r_inter", &GraphCutOptions::r_inter, "inter-frame arc radius r_T, metres")
        .integer("k", &GraphCutOptions::k, "nearest neighbours per node (k/2 across frames)")
        .number("max_colour_diff", &GraphCutOptions::max_colour_diff,
                "no arc between samples whose colours differ more (mean |dRGB|, 0-1)")
        .number("max_normal_diff", &GraphCutOptions::max_normal_diff,
                "no arc between samples whose normals differ more ((1 - n.n')/2)")
        .number("eta_c", &GraphCutOptions::eta_c, "Eq. 6 colour deviation")
        .number("eta_n", &GraphCutOptions::eta_n, "Eq. 6 normal deviation")
        .number("lambda_intra", &GraphCutOptions::lambda_intra, "weight of intra-frame arcs (lambda_I, Eq. 4)")
        .number("lambda_inter", &GraphCutOptions::lambda_inter, "weight of inter-frame arcs (lambda_T, Eq. 4)")
        .integer("components", &GraphCutOptions::gmm_components, "Gaussians per colour model (K)")
        .integer("window_overlap", &GraphCutOptions::window_overlap,
                 "out of core: frames each temporal window re-solves past its seam");
    spec_ = {"ops.select.graphcut",
             "4D graph-cut object selection (Sect. 4.2-4.4): object (red) and background (blue) strokes, as sphere "
             "centres or as screen points painted in a capture camera, and a region of interest (green) as a box or "
             "a marquee over a frame range; the labels go to a named selection. A ROI too big for --mem is cut in "
             "overlapping temporal windows.",
             {
                 {"name", T::kString, "", "the selection to write", true},
                 {"mode", T::kString, "replace", "replace, add, difference or intersection"},
                 {"roi", T::kVector, "[]", "region of interest as a box: x0, y0, z0, x1, y1, z1 (scene units)"},
                 {"roi_rect", T::kVector, "[]", "region of interest as a marquee in camera: x0, y0, x1, y1 in pixels, "
                                                "extruded through the scene"},
                 {"frames", T::kVector, "[-1, -1]", "first and last frame of the region of interest (-1: the job's)",
                  false, 2},
                 {"camera", T::kString, "", "the capture camera of roi_rect, object_stroke and background_stroke"},
                 {"object", T::kVector, "[]", "object strokes as sphere centres: x, y, z, frame, ... (scene units)"},
                 {"background", T::kVector, "[]", "background strokes as sphere centres: x, y, z, frame, ..."},
                 {"object_stroke", T::kVector, "[]", "object strokes painted in camera: x, y, frame, ... (pixels); "
                                                     "each point's sphere sits on the surface under it"},
                 {"background_stroke", T::kVector, "[]", "background strokes painted in camera: x, y, frame, ... (pixels)"},
                 {"depth", T::kString, "nearest", "screen strokes: sphere depth from the z-buffer: nearest or median"},
                 {"radius", T::kDouble, "0.05", "stroke sphere radius, metres"},
             }};
    spec_.options.insert(spec_.options.end(), cut_.specs().begin(), cut_.specs().end());
  }
  OperatorPhase phase() const override { return OperatorPhase::kStoreWrite; }

  Status check_step(const JobStep& s) const override {
    SelectMode mode;
    if (!parse_select_mode(s.text("mode"), &mode)) {
      return step_error(s, "mode", "must be replace, add, difference or intersection");
    }
    auto groups = [&](const char* opt, size_t n, const char* what) {
      return s.vec(opt).size() % n == 0
                 ? Status::ok()
                 : step_error(s, opt, std::string("strokes are ") + what + " (groups of " + std::to_string(n) + ")");
    };
    for (const char* opt : {"object", "background"}) HV_RETURN_IF_ERROR(groups(opt, 4, "x, y, z, frame, ..."));
    for (const char* opt : {"object_stroke", "background_stroke"}) HV_RETURN_IF_ERROR(groups(opt, 3, "x, y, frame, ..."));
    for (const std::string side : {"object", "background"}) {
      if (s.vec(side).empty() && s.vec(side + "_stroke").empty()) {
        return step_error(s, side, "the cut needs " + side + " strokes: " + side + " = [x, y, z, frame, ...] or " +
                                       side + "_stroke = [x, y, frame, ...] with camera");
      }
    }
    const auto& r = s.vec("roi");
    const auto& q = s.vec("roi_rect");
    if (r.empty() == q.empty()) {
      return step_error(s, "roi", "give the region of interest once: roi = [x0, y0, z0, x1, y1, z1] or roi_rect = "
                                  "[x0, y0, x1, y1] with camera");
    }
    if (!r.empty() && (r.size() != 6 || !(r[3] > r[0] && r[4] > r[1] && r[5] > r[2]))) {
      return step_error(s, "roi", "the box is [x0, y0, z0, x1, y1, z1] with x1 > x0, y1 > y0, z1 > z0");
    }
    if (!q.empty() && (q.size() != 4 || !(q[2] > q[0] && q[3] > q[1]))) {
      return step_error(s, "roi_rect", "the marquee is [x0, y0, x1, y1] with x1 > x0, y1 > y0");
    }
    if ((!q.empty() || !s.vec("object_stroke").empty() || !s.vec("background_stroke").empty()) &&
        s.text("camera").empty()) {
      return step_error(s, "camera", "roi_rect and screen strokes need camera = \"<capture camera>\"");
    }
    if (s.text("depth") != "nearest" && s.text("depth") != "median") {
      return step_error(s, "depth", "must be nearest or median");
    }
    if (s.integer("window_overlap") < 0) return step_error(s, "window_overlap", "must be >= 0");
    if (s.integer("components") < 1 || s.integer("k") < 1) {
      return step_error(s, "components", "components and k must be >= 1");
    }
    return Status::ok();
  }

  Status check_inputs(const JobStep& s, CheckContext* ctx) const override {
    ctx->selections.insert(s.text("name"));
    std::vector<std::pair<std::string, size_t>> screen;  // options in pixels, with their stride
    if (!s.vec("roi_rect").empty()) screen.emplace_back("roi_rect", 2);
    for (const char* o : {"object_stroke", "background_stroke"}) {
      if (!s.vec(o).empty()) screen.emplace_back(o, 3);
    }
    if (screen.empty()) return Status::ok();
    HV_RETURN_IF_ERROR(need_capture_camera(s, "camera", ctx->capture));
    const Camera* cam = ctx->capture->camera(s.text("camera"));
    for (const auto& [option, stride] : screen) HV_RETURN_IF_ERROR(check_screen_points(s, option, stride, *cam));
    return Status::ok();
  }

  // The cut streams its labels frame by frame; they are written into the store a tile
  // time-slab at a time (all tiles of cell_frames frames), inside one transaction, so no
  // more than one window's and one slab's labels are held.
  Status write_store(const JobStep& s, const WriteContext& ctx, StepReport* report) const override {
    Store* store = ctx.store;
    const double fps = store->options().grid.fps;
    const Camera* cam = ctx.capture ? ctx.capture->camera(s.text("camera")) : nullptr;
    const auto& fr = s.vec("frames");
    GraphCutOptions o = cut_.read(s);
    o.first_frame = frame_or(static_cast<int64_t>(fr[0]), ctx.first);
    o.last_frame = frame_or(static_cast<int64_t>(fr[1]), ctx.last);
    // The tile cache has its quarter of --mem; the graph gets half; the rest is the frame
    // being read and the labels of one tile slab.
    o.max_graph_bytes = ctx.mem_bytes / 2;
    std::unique_ptr<Region> roi;
    if (!s.vec("roi").empty()) {
      const auto& r = s.vec("roi");
      roi = std::make_unique<BoxRegion>(Eigen::Vector3d(r[0], r[1], r[2]), Eigen::Vector3d(r[3], r[4], r[5]),
                                        o.first_frame, o.last_frame, fps);
    } else {
      const auto& r = s.vec("roi_rect");
      roi = std::make_unique<ScreenRegion>(
          ScreenRegion::marquee(*cam, r[0], r[1], r[2], r[3], o.first_frame, o.last_frame, fps));
    }
    std::unique_ptr<SphereRegion> object, background;
    HV_RETURN_IF_ERROR(stroke_region(*store, s, "object", "object_stroke", cam, &object));
    HV_RETURN_IF_ERROR(stroke_region(*store, s, "background", "background_stroke", cam, &background));
    SelectMode mode;
    parse_select_mode(s.text("mode"), &mode);
    std::unique_ptr<SelectionEdit> edit;
    Status st = SelectionEdit::begin(store, s.text("name"), mode, &edit);
    if (!st.is_ok()) return st.with_context(s.where("name"));
    const Grid& grid = store->options().grid;
    std::vector<uint64_t> slab_ids;
    auto sink = [&](int frame, const std::vector<uint64_t>& ids) {
      slab_ids.insert(slab_ids.end(), ids.begin(), ids.end());
      const int32_t slab = grid.cell_of_frame(frame);
      if (frame != o.last_frame && grid.cell_of_frame(frame + 1) == slab) return Status::ok();
      Status w = edit->apply(IdRegion(std::move(slab_ids)), slab, slab);
      slab_ids.clear();
      return w;
    };
    GraphCutStats cut;
    st = graphcut_select(*store, *roi, *object, *background, o, sink, &cut);
    if (!st.is_ok()) return option_error(s, st);
    spdlog::info("step {} ({}): {} nodes in the ROI, {} object and {} background seeds, {} intra- and {} "
                 "inter-frame arcs, {} selected, {} windows, build {:.2f} s, max-flow {:.2f} s",
                 s.index + 1, s.op, cut.nodes, cut.object_seeds, cut.background_seeds, cut.intra_arcs, cut.inter_arcs,
                 cut.selected, cut.windows, cut.build_seconds, cut.solve_seconds);
    SelectStats sel;
    st = edit->commit(&sel);
    if (!st.is_ok()) return st.with_context(s.where("name"));
    report->samples = sel.selected;
    report->tiles_read = sel.tiles_visited;
    report->seconds = cut.build_seconds + cut.solve_seconds;
    report->windows = cut.windows;
    return Status::ok();
  }

 private:
  // The region a graph-cut option names: sphere centres, then screen strokes (camera).
  static Status stroke_region(const Store& store, const JobStep& s, const std::string& spheres,
                              const std::string& strokes, const Camera* cam, std::unique_ptr<SphereRegion>* out) {
    std::vector<BrushDab> dabs = sphere_dabs(s.vec(spheres));
    if (!s.vec(strokes).empty()) HV_RETURN_IF_ERROR(brush_dabs(store, s, strokes, 3, 0, *cam, &dabs));
    *out = std::make_unique<SphereRegion>(dabs, s.number("radius") * store.options().units_per_metre,
                                          store.options().grid.fps);
    return Status::ok();
  }

  // The cut's message starts with the option at fault ("object: ..."): name the step's.
  static Status option_error(const JobStep& s, const Status& st) {
    const std::string& m = st.message();
    const size_t colon = m.find(": ");
    std::string opt = colon == std::string::npos ? "" : m.substr(0, colon);
    if (opt != "object" && opt != "background" && opt != "roi") return st.with_context(s.where("name"));
    if (opt == "object" && s.vec("object").empty()) opt = "object_stroke";
    if (opt == "background" && s.vec("background").empty()) opt = "background_stroke";
    if (opt == "roi" && s.vec("roi").empty()) opt = "roi_rect";
    return step_error(s, opt, m.substr(colon + 2));
  }

  OptionBinding<GraphCutOptions> cut_;
};

}  // namespace

const Operator* graphcut_operator() {
  static const GraphCutOp op;
  return &op;
}

}  // namespace hv
