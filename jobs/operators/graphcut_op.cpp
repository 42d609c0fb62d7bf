// ops.select.graphcut: 4D graph-cut object selection (paper Sect. 4.2-4.4).
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "jobs/operators/operators.h"
#include "jobs/operators/selection_target.h"
#include "jobs/operators/support/cut_sessions.h"
#include "jobs/operators/support/screen_strokes.h"
#include "jobs/src/option_binding.h"
#include "ops/ops.h"
#include "store/base/log.h"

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
        .number("lambda_intra", &GraphCutOptions::lambda_intra,
                "weight of intra-frame arcs (lambda_I, Eq. 4)")
        .number("lambda_inter", &GraphCutOptions::lambda_inter,
                "weight of inter-frame arcs (lambda_T, Eq. 4)")
        .integer("components", &GraphCutOptions::gmm_components, "Gaussians per colour model (K)")
        .integer("window_overlap", &GraphCutOptions::window_overlap,
                 "out of core: frames each temporal window re-solves past its seam")
        .flag("grid_arcs", &GraphCutOptions::grid_arcs,
              "also join captured samples of neighbouring pixels of one camera (joins the layers "
              "of quantised depth)")
        .number(
            "grid_discontinuity", &GraphCutOptions::grid_discontinuity,
            "grid arcs: relative depth jump that separates surfaces (as ingest's --discontinuity)");
    spec_ = {"ops.select.graphcut",
             "4D graph-cut object selection (Sect. 4.2-4.4): object (red) and background (blue) "
             "strokes painted on "
             "views (capture cameras, or render steps' cameras at a frame), or as sphere centres, "
             "and a region of "
             "interest (green) as a box, or marquees in one or more views, over a frame range; the "
             "labels go to a "
             "named selection. A ROI too big for --mem is cut in overlapping temporal windows.",
             {
                 {"roi", T::kVector, "[]",
                  "region of interest as a box: x0, y0, z0, x1, y1, z1 (scene units)"},
                 {"roi_rect", T::kVector, "[]",
                  "region of interest as a marquee in camera: x0, y0, x1, y1 in pixels, "
                  "extruded through the scene"},
                 {"frames", T::kVector, "[-1, -1]",
                  "first and last frame of the region of interest (-1: the job's)", false, 2},
                 {"camera", T::kString, "",
                  "the capture camera of roi_rect, object_stroke and background_stroke"},
                 {"object", T::kVector, "[]",
                  "object strokes as sphere centres: x, y, z, frame, ... (scene units)"},
                 {"background", T::kVector, "[]",
                  "background strokes as sphere centres: x, y, z, frame, ..."},
                 {"object_stroke", T::kVector, "[]",
                  "object strokes painted in camera: x, y, frame, ... (pixels); "
                  "each point's sphere sits on the surface under it"},
                 {"background_stroke", T::kVector, "[]",
                  "background strokes painted in camera: x, y, frame, ... (pixels)"},
                 {"object_strokes", T::kStrokes, "[]",
                  "object strokes painted on views, each its own: [{camera = \"cam0\" (or view = "
                  "N, the camera of "
                  "render step N), frame = 0, points = [x, y, x, y, ...]}, ...]; a polyline in "
                  "pixels, brushed along"},
                 {"background_strokes", T::kStrokes, "[]",
                  "background strokes painted on views, as object_strokes"},
                 {"roi_marquees", T::kStrokes, "[]",
                  "region of interest as marquees drawn in one or more views: [{camera (or view, "
                  "frame), points = "
                  "[x0, y0, x1, y1]}, ...], each extruded through its view; the ROI is what all of "
                  "them hold"},
                 {"depth", T::kString, "nearest",
                  "screen strokes: sphere depth from the z-buffer: nearest or median"},
                 {"radius", T::kDouble, "0.05", "stroke sphere radius, metres"},
             }};
    const std::vector<OptionSpec> target = selection_target_options("the selection to write");
    spec_.options.insert(spec_.options.begin(), target.begin(), target.end());
    spec_.options.insert(spec_.options.end(), cut_.specs().begin(), cut_.specs().end());
  }
  OperatorPhase phase() const override { return OperatorPhase::kStoreWrite; }

  Status check_step(const JobStep& s) const override {
    auto groups = [&](const char* opt, size_t n, const char* what) {
      return s.vec(opt).size() % n == 0 ? Status::ok()
                                        : step_error(s, opt,
                                                     std::string("strokes are ") + what +
                                                         " (groups of " + std::to_string(n) + ")");
    };
    for (const char* opt : {"object", "background"})
      HV_RETURN_IF_ERROR(groups(opt, 4, "x, y, z, frame, ..."));
    for (const char* opt : {"object_stroke", "background_stroke"})
      HV_RETURN_IF_ERROR(groups(opt, 3, "x, y, frame, ..."));
    for (const std::string side : {"object", "background"}) {
      if (s.vec(side).empty() && s.vec(side + "_stroke").empty() &&
          s.at(side + "_strokes").strokes.empty()) {
        return step_error(s, side,
                          "the cut needs " + side + " strokes: " + side +
                              "_strokes = [{camera, frame, "
                              "points = [x, y, ...]}, ...], " +
                              side + " = [x, y, z, frame, ...] or " + side +
                              "_stroke = [x, y, frame, ...] with camera");
      }
    }
    const auto& r = s.vec("roi");
    const auto& q = s.vec("roi_rect");
    if (r.empty() + q.empty() + s.at("roi_marquees").strokes.empty() != 2) {
      return step_error(
          s, "roi",
          "give the region of interest once: roi = [x0, y0, z0, x1, y1, z1], roi_rect = "
          "[x0, y0, x1, y1] with camera, or roi_marquees = [{camera, points = [x0, y0, x1, "
          "y1]}, ...]");
    }
    if (!r.empty() && (r.size() != 6 || !(r[3] > r[0] && r[4] > r[1] && r[5] > r[2]))) {
      return step_error(s, "roi",
                        "the box is [x0, y0, z0, x1, y1, z1] with x1 > x0, y1 > y0, z1 > z0");
    }
    if (!q.empty() && (q.size() != 4 || !(q[2] > q[0] && q[3] > q[1]))) {
      return step_error(s, "roi_rect", "the marquee is [x0, y0, x1, y1] with x1 > x0, y1 > y0");
    }
    if ((!q.empty() || !s.vec("object_stroke").empty() || !s.vec("background_stroke").empty()) &&
        s.text("camera").empty()) {
      return step_error(s, "camera",
                        "roi_rect and screen strokes need camera = \"<capture camera>\"");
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
    HV_RETURN_IF_ERROR(add_new_selection(s, "name", false, ctx));
    HV_RETURN_IF_ERROR(check_step_frames(s, "frames", *ctx));
    HV_RETURN_IF_ERROR(check_strokes(s, "roi_marquees", 4, *ctx));
    for (const char* o : {"object_strokes", "background_strokes"})
      HV_RETURN_IF_ERROR(check_strokes(s, o, 0, *ctx));
    std::vector<std::pair<std::string, size_t>> screen;  // options in pixels, with their stride
    if (!s.vec("roi_rect").empty()) screen.emplace_back("roi_rect", 2);
    for (const char* o : {"object_stroke", "background_stroke"}) {
      if (!s.vec(o).empty()) screen.emplace_back(o, 3);
    }
    if (screen.empty()) return Status::ok();
    HV_RETURN_IF_ERROR(need_capture_camera(s, "camera", ctx->capture));
    const Camera* cam = ctx->capture->camera(s.text("camera"));
    for (const auto& [option, stride] : screen)
      HV_RETURN_IF_ERROR(check_screen_points(s, option, stride, *cam));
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
    o.cancelled = ctx.cancelled;
    o.first_frame = frame_or(static_cast<int64_t>(fr[0]), ctx.first);
    o.last_frame = frame_or(static_cast<int64_t>(fr[1]), ctx.last);
    // The tile cache has its quarter of --mem; the graph gets half; the rest is the frame
    // being read and the labels of one tile slab.
    o.max_graph_bytes = ctx.mem_bytes / 2;
    const std::unique_ptr<Region> roi = roi_region(s, ctx, cam, o, fps);
    // A front end's kept session refines when only the strokes changed (its labels are a
    // fresh cut's), and its z-buffers serve the strokes again.
    std::unique_ptr<GraphCutSession> session;
    std::unique_ptr<StrokeZBuffer> zbuffer;
    std::string key;
    if (ctx.cut_sessions) {
      key = session_key(s, ctx, cam, o);
      ctx.cut_sessions->take(key + at_version(*store), &session, &zbuffer);
    }
    const bool refined = session != nullptr;
    if (!zbuffer) zbuffer = std::make_unique<StrokeZBuffer>(ctx.mem_bytes / 8);
    std::unique_ptr<SphereRegion> object, background;
    std::vector<StrokeRef> object_refs, background_refs;
    HV_RETURN_IF_ERROR(
        stroke_region(*store, s, ctx, "object", cam, zbuffer.get(), &object, &object_refs));
    HV_RETURN_IF_ERROR(stroke_region(*store, s, ctx, "background", cam, zbuffer.get(), &background,
                                     &background_refs));
    if (!ctx.cut_sessions) zbuffer.reset();  // nobody keeps them: the graph gets their memory
    const SelectMode mode = selection_mode(s);
    std::unique_ptr<SelectionEdit> edit;
    Status st = SelectionEdit::begin(store, s.text("name"), mode, &edit);
    if (!st.is_ok()) return step_status(s, "name", st);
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
    CutProgress progress;
    if (ctx.progress)
      progress = [&](const char* phase, int done, int total) {
        ctx.progress(phase, done, total, "frames");
      };
    if (refined) {
      st = session->refine(*object, *background, &cut.failed_part);
      if (st.is_ok()) {
        cut = session->stats();
        st = session->labels(sink);
        const int frames = o.last_frame - o.first_frame + 1;
        if (progress) progress("cutting", frames, frames);
      }
      if (!st.is_ok()) session.reset();
    } else {  // a front end keeps the graph where the ROI fits one window
      st = graphcut_select(*store, *roi, *object, *background, o, sink, &cut, progress,
                           ctx.cut_sessions ? &session : nullptr);
    }
    if (!st.is_ok()) return option_error(s, st, cut.failed_part);
    warn_unseeded(s, cut, object_refs, background_refs);
    if (cut.intra_arcs + cut.inter_arcs + cut.grid_arcs == 0 && cut.nodes > 1) {
      spdlog::warn(
          "{}: the region of interest's {} samples have no arcs between them, so the cut is by "
          "colour alone "
          "(raise r_intra and r_inter above the sample spacing, or loosen max_colour_diff and "
          "max_normal_diff)",
          s.where("name"), cut.nodes);
    }
    spdlog::info(
        "step {} ({}): {} nodes in the ROI, {} object and {} background seeds; arcs: {} "
        "intra-frame, {} "
        "inter-frame, {} pixel-grid; dropped: {} by colour, {} by normal, {} by depth jump; {} "
        "components, "
        "{} with {} nodes reached by no stroke; {} selected, {} windows, build {:.2f} s, max-flow "
        "{:.2f} s",
        s.index + 1, s.op, cut.nodes, cut.object_seeds, cut.background_seeds, cut.intra_arcs,
        cut.inter_arcs, cut.grid_arcs, cut.dropped_colour, cut.dropped_normal, cut.dropped_jump,
        cut.components, cut.unseeded_components, cut.unseeded_nodes, cut.selected, cut.windows,
        cut.build_seconds, cut.solve_seconds);
    for (const auto& [side, refs, n] :
         {std::tuple{"object", &object_refs, &cut.object_stroke_samples},
          std::tuple{"background", &background_refs, &cut.background_stroke_samples}}) {
      for (size_t i = 0; i < refs->size() && i < n->size(); ++i) {
        spdlog::info("step {} ({}): {} stroke {}: {} samples in the ROI", s.index + 1, s.op, side,
                     (*refs)[i].name(), (*n)[i]);
      }
    }
    SelectStats sel;
    st = edit->commit(&sel);
    if (!st.is_ok()) return step_status(s, "name", st);
    if (session)
      ctx.cut_sessions->keep(key + at_version(*store), std::move(session), std::move(zbuffer));
    report->samples = sel.selected;
    report->tiles_read = sel.tiles_visited;
    report->seconds = cut.build_seconds + cut.solve_seconds;
    nlohmann::json d = details(cut, object_refs, background_refs);
    d["graph_kept"] = refined;  // refined the graph of the cut before (hv serve)
    report->details = d.dump();
    return Status::ok();
  }

 private:
  // The region of interest: a box, a marquee in camera, or the marquees of roi_marquees
  // intersected, over the cut's frames.
  static std::unique_ptr<Region> roi_region(const JobStep& s, const WriteContext& ctx,
                                            const Camera* cam, const GraphCutOptions& o,
                                            double fps) {
    if (!s.vec("roi").empty()) {
      const auto& r = s.vec("roi");
      return std::make_unique<BoxRegion>(Eigen::Vector3d(r[0], r[1], r[2]),
                                         Eigen::Vector3d(r[3], r[4], r[5]), o.first_frame,
                                         o.last_frame, fps);
    }
    if (!s.vec("roi_rect").empty()) {
      const auto& r = s.vec("roi_rect");
      return std::make_unique<ScreenRegion>(
          ScreenRegion::marquee(*cam, r[0], r[1], r[2], r[3], o.first_frame, o.last_frame, fps));
    }
    std::vector<std::unique_ptr<Region>> parts;
    for (const JobStroke& k : s.at("roi_marquees").strokes) {
      const Camera view = stroke_camera(k, ctx.capture, *ctx.steps, ctx.first, ctx.last);
      const auto& r = k.points;
      parts.push_back(std::make_unique<ScreenRegion>(
          ScreenRegion::marquee(view, r[0], r[1], r[2], r[3], o.first_frame, o.last_frame, fps)));
    }
    return std::make_unique<AllOfRegion>(std::move(parts));
  }

  // Everything the cut's graph depends on but its strokes (and the selection it writes):
  // the options as resolved, the ROI's cameras, the frames and the graph budget.
  static std::string session_key(const JobStep& s, const WriteContext& ctx, const Camera* cam,
                                 const GraphCutOptions& o) {
    std::ostringstream k;
    k.precision(17);
    for (const auto& [name, v] : s.options) {
      if (name.rfind("object", 0) == 0 || name.rfind("background", 0) == 0 || name == "radius" ||
          name == "depth" || name == "name" || name == "mode")
        continue;  // the strokes' (brushed anew by a refinement) and the selection's
      k << name << '=' << v.b << ',' << v.i << ',' << v.d << ',' << v.s << ',';
      for (double x : v.v) k << x << ' ';
      for (const JobStroke& m : v.strokes) {
        k << '{' << m.frame << ':';
        k << camera_key(stroke_camera(m, ctx.capture, *ctx.steps, ctx.first, ctx.last)) << ';';
        for (double x : m.points) k << x << ' ';
        k << '}';
      }
      k << '\n';
    }
    if (cam) k << camera_key(*cam) << ';';
    k << o.first_frame << '-' << o.last_frame << ' ' << o.max_graph_bytes << '\n';
    return k.str();
  }
  static std::string at_version(const Store& store) {
    return "store " + store.store_id() + " v" + std::to_string(store.version());
  }

  // A stroke as the job names it: a table of a strokes option, or all the points of a
  // list option (sphere centres, screen points) together.
  struct StrokeRef {
    std::string option;
    size_t index = kWhole;
    bool hit = true;  // a table stroke: whether it hit a surface in its view
    static constexpr size_t kWhole = static_cast<size_t>(-1);
    std::string name() const {
      return index == kWhole ? option : option + "[" + std::to_string(index) + "]";
    }
    std::string where(const JobStep& s) const {
      return index == kWhole ? s.where(option) : stroke_where(s, option, index);
    }
  };

  // The strokes of one side (object or background), numbered in order: the sphere
  // centres, the screen points painted in camera, then each table stroke.
  static Status stroke_region(const Store& store, const JobStep& s, const WriteContext& ctx,
                              const std::string& side, const Camera* cam, StrokeZBuffer* zbuffer,
                              std::unique_ptr<SphereRegion>* out, std::vector<StrokeRef>* refs) {
    std::vector<BrushDab> dabs = sphere_dabs(s.vec(side));
    auto number_from = [&](size_t first, const std::string& option) {
      if (first == dabs.size()) return;
      for (size_t i = first; i < dabs.size(); ++i) dabs[i].stroke = static_cast<int>(refs->size());
      refs->push_back({option});
    };
    number_from(0, side);
    const std::string points = side + "_stroke";
    if (!s.vec(points).empty()) {
      const size_t first = dabs.size();
      HV_RETURN_IF_ERROR(brush_dabs(store, s, points, 3, 0, *cam, &dabs));
      number_from(first, points);
    }
    const std::string tables = side + "_strokes";
    const auto& strokes = s.at(tables).strokes;
    for (size_t i = 0; i < strokes.size(); ++i) {
      const Camera view = stroke_camera(strokes[i], ctx.capture, *ctx.steps, ctx.first, ctx.last);
      const size_t before = dabs.size();
      HV_RETURN_IF_ERROR(
          stroke_dabs(store, s, tables, i, view, static_cast<int>(refs->size()), zbuffer, &dabs));
      refs->push_back({tables, i, dabs.size() > before});
      if (dabs.size() == before) {
        spdlog::warn("{}: the stroke hits no surface in its view at frame {}; it is skipped",
                     stroke_where(s, tables, i), strokes[i].frame);
      }
    }
    *out = std::make_unique<SphereRegion>(
        dabs, s.number("radius") * store.options().units_per_metre, store.options().grid.fps);
    return Status::ok();
  }

  // The cut's error is about one part of its input (CutPart): name that part as the step
  // spells it, the first of its options the step gives.
  static Status option_error(const JobStep& s, const Status& st, CutPart part) {
    // The views' tables first, then the camera's points, then the sphere centres (the
    // plain name, also where the step gives none of them).
    auto first_given = [&](const std::string& side, const char* points, const char* tables) {
      for (const char* o : {tables, points}) {
        const OptionValue& v = s.at(o);
        if (!v.v.empty() || !v.strokes.empty()) return std::string(o);
      }
      return side;
    };
    switch (part) {
      case CutPart::kObject:
        return step_error(s, first_given("object", "object_stroke", "object_strokes"),
                          st.message());
      case CutPart::kBackground:
        return step_error(s, first_given("background", "background_stroke", "background_strokes"),
                          st.message());
      case CutPart::kRoi:
        return step_error(s, first_given("roi", "roi_rect", "roi_marquees"), st.message());
      case CutPart::kNone:
        break;
    }
    return step_status(s, "name", st);
  }

  // Strokes that add no seed are skipped, each with a warning naming it: one that hits no
  // surface in its view (said as it is read), one whose samples all lie outside the ROI.
  static void warn_unseeded(const JobStep& s, const GraphCutStats& cut,
                            const std::vector<StrokeRef>& object,
                            const std::vector<StrokeRef>& background) {
    for (const auto& [refs, n] : {std::pair{&object, &cut.object_stroke_samples},
                                  std::pair{&background, &cut.background_stroke_samples}}) {
      for (size_t i = 0; i < refs->size(); ++i) {
        const StrokeRef& r = (*refs)[i];
        if (!r.hit || (i < n->size() && (*n)[i] > 0)) continue;
        spdlog::warn("{}: touches no sample in the region of interest; it is skipped", r.where(s));
      }
    }
  }

  // The run summary's figures of a cut ("details").
  static nlohmann::json details(const GraphCutStats& c, const std::vector<StrokeRef>& object,
                                const std::vector<StrokeRef>& background) {
    using nlohmann::json;
    auto strokes = [](const std::vector<StrokeRef>& refs, const std::vector<uint64_t>& n) {
      json a = json::array();
      for (size_t i = 0; i < refs.size() && i < n.size(); ++i)
        a.push_back({{"stroke", refs[i].name()}, {"samples", n[i]}});
      return a;
    };
    return json{{"roi_nodes", c.nodes},
                {"object_seeds", c.object_seeds},
                {"background_seeds", c.background_seeds},
                {"object_strokes", strokes(object, c.object_stroke_samples)},
                {"background_strokes", strokes(background, c.background_stroke_samples)},
                {"arcs", {{"intra", c.intra_arcs}, {"inter", c.inter_arcs}, {"grid", c.grid_arcs}}},
                {"dropped",
                 {{"colour", c.dropped_colour},
                  {"normal", c.dropped_normal},
                  {"depth_jump", c.dropped_jump},
                  {"duplicate", c.duplicates}}},
                {"components", c.components},
                {"unseeded_components", c.unseeded_components},
                {"unseeded_nodes", c.unseeded_nodes},
                {"selected", c.selected},
                {"windows", c.windows},
                {"build_seconds", c.build_seconds},
                {"solve_seconds", c.solve_seconds}};
  }

  OptionBinding<GraphCutOptions> cut_;
};

}  // namespace

const Operator* graphcut_operator() {
  static const GraphCutOp op;
  return &op;
}

}  // namespace hv
