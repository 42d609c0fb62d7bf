// Selection job steps: see jobs/src/selection_steps.h.
#include "jobs/src/selection_steps.h"

#include <algorithm>
#include <cmath>

#include "render/render.h"

namespace hv {
namespace {

const Camera* find_camera(const Capture* capture, const std::string& name) {
  return capture ? capture->camera(name) : nullptr;
}

int frame_or(int64_t v, int fallback) { return v >= 0 ? static_cast<int>(v) : fallback; }

// Screen points (x, y[, frame]) of `option` must lie in `cam`'s image.
Status check_points(const JobStep& step, const std::string& option, size_t stride, const Camera& cam) {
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

// The 3D paintbrush (Sect. 4.1): each screen point's sphere centre is the front surface
// under it, from the z-buffer of a render of its frame: the nearest depth, or the median,
// over the pixels the projected sphere covers. `pts` holds (x, y) pairs painted on
// `frame`, or (x, y, frame) triples when stride is 3.
Status brush_dabs(const Store& store, const JobStep& s, const std::string& option, size_t stride, int frame,
                  const Camera& cam, std::vector<BrushDab>* dabs) {
  const double fps = store.options().grid.fps;
  const double radius = s.number("radius") * store.options().units_per_metre;
  const auto& pts = s.vec(option);
  const auto frames = store.summary().frames;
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
    const size_t pix = static_cast<size_t>(row) * cam.width + u;
    const float z0 = z.z[pix];
    if (!(z0 > 0) || z.rgba[4 * pix + 3] < 0.5f) {
      return Status::invalid_argument(s.where(option) + ": point (" + std::to_string(u) + ", " + std::to_string(row) +
                                      ") hits no surface in " + cam.name + " at frame " + std::to_string(f));
    }
    const int r_px = std::max(1, static_cast<int>(std::ceil(cam.K(0, 0) * radius / z0)));
    std::vector<float> zs;
    for (int y = std::max(0, row - r_px); y <= std::min(cam.height - 1, row + r_px); ++y) {
      for (int x = std::max(0, u - r_px); x <= std::min(cam.width - 1, u + r_px); ++x) {
        const float v = z.z[static_cast<size_t>(y) * cam.width + x];
        if (v > 0 && (x - u) * (x - u) + (y - row) * (y - row) <= r_px * r_px) zs.push_back(v);
      }
    }
    float depth = *std::min_element(zs.begin(), zs.end());
    if (s.text("depth") == "median") {
      std::nth_element(zs.begin(), zs.begin() + zs.size() / 2, zs.end());
      depth = zs[zs.size() / 2];
    }
    // The pixel's ray has camera z = 1, so depth z is the point z * ray + c.
    dabs->push_back(BrushDab{cam.centre() + depth * cam.ray(u, cam.v_of_row(row)), f});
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

Status open_writer(const SelectionContext& ctx, std::unique_ptr<Store>* out) {
  return Store::open(Env::posix(), ctx.store, OpenMode::kWriter, ctx.cache_bytes, out);
}

// The region a graph-cut option names: sphere centres, then screen strokes (camera).
Status stroke_region(const Store& store, const JobStep& s, const std::string& spheres, const std::string& strokes,
                     const Camera* cam, std::unique_ptr<SphereRegion>* out) {
  std::vector<BrushDab> dabs = sphere_dabs(s.vec(spheres));
  if (!s.vec(strokes).empty()) HV_RETURN_IF_ERROR(brush_dabs(store, s, strokes, 3, 0, *cam, &dabs));
  *out = std::make_unique<SphereRegion>(dabs, s.number("radius") * store.options().units_per_metre,
                                        store.options().grid.fps);
  return Status::ok();
}

}  // namespace

Status need_capture_camera(const JobStep& step, const std::string& option, const Capture* capture) {
  const std::string& name = step.text(option);
  if (!capture) {
    return Status::invalid_argument(step.where(option) + ": camera '" + name +
                                    "' is a capture camera, so the job needs job.capture = \"capture.toml\"");
  }
  if (!capture->camera(name)) {
    return Status::invalid_argument(step.where(option) + ": no camera '" + name + "' in " + capture->path +
                                    " (it has " + capture->camera_names() + ")");
  }
  return Status::ok();
}

Status validate_selection_step(const JobStep& step, const Capture* capture) {
  std::vector<std::pair<std::string, size_t>> screen;  // options in pixels, with their stride
  if (step.op == "ops.select") {
    const std::string& tool = step.text("tool");
    if (tool == "spheres") return Status::ok();
    screen.emplace_back(tool == "brush" ? "stroke" : tool == "lasso" ? "polygon" : "rect", 2);
  } else {
    if (!step.vec("roi_rect").empty()) screen.emplace_back("roi_rect", 2);
    for (const char* o : {"object_stroke", "background_stroke"}) {
      if (!step.vec(o).empty()) screen.emplace_back(o, 3);
    }
    if (screen.empty()) return Status::ok();
  }
  HV_RETURN_IF_ERROR(need_capture_camera(step, "camera", capture));
  const Camera* cam = capture->camera(step.text("camera"));
  for (const auto& [option, stride] : screen) HV_RETURN_IF_ERROR(check_points(step, option, stride, *cam));
  return Status::ok();
}

Status run_select_step(const SelectionContext& ctx, const JobStep& s, SelectionStepResult* out) {
  std::unique_ptr<Store> store;
  HV_RETURN_IF_ERROR(open_writer(ctx, &store));
  const double fps = store->options().grid.fps;
  const std::string& tool = s.text("tool");
  std::unique_ptr<Region> region;
  if (tool == "marquee" || tool == "lasso") {
    const Camera& cam = *find_camera(ctx.capture, s.text("camera"));
    const auto& fr = s.vec("frames");
    const int a = frame_or(static_cast<int64_t>(fr[0]), ctx.first), b = frame_or(static_cast<int64_t>(fr[1]), ctx.last);
    std::vector<Eigen::Vector2d> poly;
    if (tool == "marquee") {
      const auto& r = s.vec("rect");
      poly = {{r[0], r[1]}, {r[2], r[1]}, {r[2], r[3]}, {r[0], r[3]}};
    } else {
      const auto& p = s.vec("polygon");
      for (size_t i = 0; i + 1 < p.size(); i += 2) poly.emplace_back(p[i], p[i + 1]);
    }
    region = std::make_unique<ScreenRegion>(cam, poly, a, b, fps);
  } else {
    std::vector<BrushDab> dabs;
    if (tool == "brush") {
      HV_RETURN_IF_ERROR(brush_dabs(*store, s, "stroke", 2, frame_or(s.integer("frame"), ctx.first),
                                    *find_camera(ctx.capture, s.text("camera")), &dabs));
    } else {
      dabs = sphere_dabs(s.vec("spheres"));
    }
    region = std::make_unique<SphereRegion>(dabs, s.number("radius") * store->options().units_per_metre, fps);
  }
  SelectMode mode;
  parse_select_mode(s.text("mode"), &mode);
  Status st = apply_selection(store.get(), s.text("name"), *region, mode, &out->select);
  return st.is_ok() ? st : st.with_context(s.where("name"));
}

// The cut streams its labels frame by frame; they are written into the store a tile
// time-slab at a time (all tiles of cell_frames frames), inside one transaction, so no
// more than one window's and one slab's labels are held.
Status run_graphcut_step(const SelectionContext& ctx, const JobStep& s, SelectionStepResult* out) {
  std::unique_ptr<Store> store;
  HV_RETURN_IF_ERROR(open_writer(ctx, &store));
  const double fps = store->options().grid.fps;
  const Camera* cam = find_camera(ctx.capture, s.text("camera"));
  const auto& fr = s.vec("frames");
  GraphCutOptions o;
  o.first_frame = frame_or(static_cast<int64_t>(fr[0]), ctx.first);
  o.last_frame = frame_or(static_cast<int64_t>(fr[1]), ctx.last);
  o.r_intra = s.number("r_intra");
  o.r_inter = s.number("r_inter");
  o.k = static_cast<int>(s.integer("k"));
  o.max_colour_diff = s.number("max_colour_diff");
  o.max_normal_diff = s.number("max_normal_diff");
  o.eta_c = s.number("eta_c");
  o.eta_n = s.number("eta_n");
  o.lambda_intra = s.number("lambda_intra");
  o.lambda_inter = s.number("lambda_inter");
  o.gmm_components = static_cast<int>(s.integer("components"));
  o.window_overlap = static_cast<int>(s.integer("window_overlap"));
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
    roi = std::make_unique<ScreenRegion>(ScreenRegion::marquee(*cam, r[0], r[1], r[2], r[3], o.first_frame,
                                                               o.last_frame, fps));
  }
  std::unique_ptr<SphereRegion> object, background;
  HV_RETURN_IF_ERROR(stroke_region(*store, s, "object", "object_stroke", cam, &object));
  HV_RETURN_IF_ERROR(stroke_region(*store, s, "background", "background_stroke", cam, &background));
  SelectMode mode;
  parse_select_mode(s.text("mode"), &mode);
  std::unique_ptr<SelectionEdit> edit;
  Status st = SelectionEdit::begin(store.get(), s.text("name"), mode, &edit);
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
  st = graphcut_select(*store, *roi, *object, *background, o, sink, &out->cut);
  if (!st.is_ok()) {
    // The message starts with the option at fault ("object: ...").
    const std::string& m = st.message();
    const size_t colon = m.find(": ");
    std::string opt = colon == std::string::npos ? "" : m.substr(0, colon);
    if (opt != "object" && opt != "background" && opt != "roi") return st.with_context(s.where("name"));
    if (opt == "object" && s.vec("object").empty()) opt = "object_stroke";
    if (opt == "background" && s.vec("background").empty()) opt = "background_stroke";
    if (opt == "roi" && s.vec("roi").empty()) opt = "roi_rect";
    return Status::invalid_argument(s.where(opt) + ": " + m.substr(colon + 2));
  }
  st = edit->commit(&out->select);
  return st.is_ok() ? st : st.with_context(s.where("name"));
}

}  // namespace hv
