// render.splat: EWA splatting with boundary matting and view-dependent texturing
// (paper Sect. 6) of the slice in force, to EXR/PNG frames and, after them, an MP4.
#include <cstdlib>
#include <filesystem>

#include "jobs/operators/operators.h"
#include "jobs/operators/support/view_camera.h"
#include "jobs/src/option_binding.h"
#include "jobs/system/spawn.h"
#include "render/render.h"
#include "render/shadow.h"
#include "store/base/log.h"
#include "store/env.h"

namespace hv {
namespace {

constexpr int64_t kMaxImageSide = 16384;
constexpr size_t kBytesPerPixel =
    4 * 4 + 4 + 4 + 24;  // the image (RGBA, Z, id) and the writers' rows
// An EXR compressed on more than one thread: OpenEXR's scanline blocks in flight and its
// threads' heaps (measured: 4-6 MiB more at 1024 x 768, docs/PERFORMANCE.md), and the
// copy of Z the writer makes to write +inf where nothing was drawn (4 bytes).
constexpr size_t kExrThreadsBytesPerPixel = 8 + sizeof(float);

// "a/b/frame-{frame:04}" -> printf-style "a/b/frame-%04d" for ffmpeg, and "a/b/frame" for
// the video's own name.
void video_names(const std::string& studio_pattern, std::string* printf_pattern,
                 std::string* stem) {
  const std::string pattern = canonical_frame_pattern(studio_pattern);
  const size_t p = pattern.find("{frame");
  const size_t e = p == std::string::npos ? p : pattern.find('}', p);
  if (p == std::string::npos || e == std::string::npos) {
    *printf_pattern = pattern;
    *stem = pattern;
    return;
  }
  const std::string spec = pattern.substr(p + 6, e - p - 6);
  const int width = spec.size() > 1 ? std::atoi(spec.c_str() + 1) : 0;
  auto literal = [](std::string t) {  // ffmpeg's image2 patterns take "%%" for a '%'
    for (size_t i = t.find('%'); i != std::string::npos; i = t.find('%', i + 2))
      t.insert(i, 1, '%');
    return t;
  };
  *printf_pattern = literal(pattern.substr(0, p)) +
                    (width ? "%0" + std::to_string(width) + "d" : "%d") +
                    literal(pattern.substr(e + 1));
  std::string s = pattern.substr(0, p);
  while (!s.empty() && (s.back() == '-' || s.back() == '_' || s.back() == '.')) s.pop_back();
  *stem = s + pattern.substr(e + 1);
}

// The splatter's working memory, kept across a run's units (render/splat.h).
struct SplatUnitScratch : UnitScratch {
  SplatScratch splat;
};

class SplatOp final : public Operator {
 public:
  SplatOp() {
    using T = OptionType;
    splat_
        .number("splat_scale", &SplatOptions::splat_scale,
                "Gaussian std-dev per unit of a sample's tangents")
        .number("lowpass", &SplatOptions::lowpass, "EWA low-pass filter variance, px^2")
        .number("cutoff", &SplatOptions::cutoff, "splat extent, standard deviations")
        .number("colour_power", &SplatOptions::colour_power,
                "colour blend weights w^colour_power: sharper colour, same coverage (1: w)")
        .number("depth_tolerance", &SplatOptions::depth_tolerance,
                "relative depth window of the visible surface")
        .number("surface_radius", &SplatOptions::surface_radius,
                "standard deviations of a splat that form the visible surface (no see-through gaps "
                "from 2)")
        .number("boundary_alpha", &SplatOptions::boundary_alpha,
                "alpha of silhouette samples (boundary matting; 1 = off)")
        .number("view_power", &SplatOptions::view_power,
                "view-dependent texturing: how sharply the camera nearest the view dominates (0: "
                "plain blend)");
    files_
        .choice("exr_compression", &FrameCompression::exr, exr_compression_names(),
                "exr: lossless, 'zip' (16 scanlines a block), 'zips' (one), 'piz', 'rle' (several "
                "times faster "
                "to write, files about 30 % larger) or 'none'")
        .choice("png_compression", &FrameCompression::png,
                {{"fast", PngCompression::kFast}, {"small", PngCompression::kSmall}},
                "'fast' (zlib run-length: 5-7x faster to write, files within 10 %) or 'small' "
                "(zlib level 6)");
    spec_ = {
        "render.splat",
        "Render the current slice with EWA splatting and boundary matting (Sect. 6) to EXR/PNG "
        "frames.",
        {
            {"output",
             T::kString,
             "",
             "output path without extension; {frame} / {frame:04} expand",
             true,
             0,
             {},
             /*frame_pattern=*/true},
            {"camera", T::kString, "cam0",
             "a capture camera's name, 'orbit', 'path' (keyframes), 'matrix' "
             "(K and world_to_camera below) or 'auto' (frames the slice's bounds)"},
            {"K", T::kVector, "[500, 0, 319.5, 0, 500, 239.5, 0, 0, 1]",
             "matrix: intrinsics, row-major 3x3, pixels", false, 9},
            {"world_to_camera", T::kVector, "[1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0]",
             "matrix: pose [R|t], row-major 3x4 (x right, y down, z forward)", false, 12},
            {"width", T::kInt, "0",
             "image width (0: the capture camera's, else " + std::to_string(kDefaultViewWidth) +
                 ")"},
            {"height", T::kInt, "0",
             "image height (0: the capture camera's, else " + std::to_string(kDefaultViewHeight) +
                 ")"},
            {"fov", T::kDouble, "60", "horizontal field of view of virtual cameras, degrees"},
            {"orbit_centre", T::kVector, "[0, 1, -1]", "orbit: point looked at", false, 3},
            {"orbit_radius", T::kDouble, "3.5", "orbit: distance from the centre"},
            {"orbit_height", T::kDouble, "0.8", "orbit: height above the centre"},
            {"orbit_degrees", T::kVector, "[-60, 60]", "orbit: start and end angle (0 = +z)", false,
             2},
            {"keyframes", T::kKeyframes, "[]",
             "path: [{frame, position = [x,y,z], look_at = [x,y,z]}, ...]"},
            {"exr", T::kBool, "true", "write OUTPUT.exr (R, G, B, A, Z, id; shadow with a light)"},
            files_.specs()[0],  // exr_compression
            {"png", T::kBool, "true",
             "write OUTPUT.png (8-bit sRGB + alpha, or the display below)"},
            files_.specs()[1],  // png_compression
            {"display", T::kString, "",
             "OpenColorIO display for the PNG and MP4 frames ('': the sRGB curve)"},
            {"view", T::kString, "", "display: its view ('': the display's default)"},
            {"ocio_config", T::kString, "",
             "display: the .ocio config ('': job.capture's, else $OCIO's, else "
             "OIIO's built-in)"},
            {"ocio_working_space", T::kString, "",
             "display: the config's linear Rec.709 space ('': "
             "job.capture's, else the scene_linear role)"},
            {"video", T::kBool, "false",
             "after the last frame, encode the PNGs to an MP4 with ffmpeg, if installed"},
            {"video_crf", T::kInt, "18",
             "the MP4's H.264 quality: 0 lossless, 18 visually lossless, 23 ffmpeg's default, 51 "
             "worst"},
            {"view_dependent", T::kBool, "true",
             "time slices with job.capture: weight colours by capture camera "
             "angle (view-dependent texturing), and spread samples by its cameras' depth_error"},
            {"selection", T::kString, "", "render only this named selection's samples (a cutout)"},
            {"evidence", T::kBool, "true",
             "a cutout (view_dependent) reads every sample and keeps the rest as evidence of free "
             "space, so other cameras' footprints past its silhouettes stay out "
             "(render/splat.h); false: reads the selection alone, as fast as "
             "its size"},
        }};
    spec_.options.insert(spec_.options.end(), splat_.specs().begin(), splat_.specs().end());
    shadow_
        .integer("shadow_map_size", &ShadowOptions::map_size, "shadow map texels along each side")
        .number("shadow_bias", &ShadowOptions::bias,
                "how far (scene units) a receiver must lie behind a caster")
        .integer("shadow_softness", &ShadowOptions::pcf_radius,
                 "percentage-closer filter radius in texels (0: hard edges)")
        .flag("shadow_all_cast", &ShadowOptions::all_cast,
              "every sample casts (default: only edited and inserted objects; the footage has its "
              "own shadows)");
    OptionSpec light{"light", T::kString, "",
                     "shadow mapping (Sect. 5): '' (none), 'directional', 'spot' or 'point'"};
    light.choices = {"", "directional", "spot", "point"};
    spec_.options.push_back(light);
    light_
        .vec3("light_direction", &ShadowLight::direction,
              "light: where its light travels (spot: the cone's axis)")
        .vec3("light_position", &ShadowLight::position,
              "spot and point: where the light is (scene units)")
        .number("spot_angle", &ShadowLight::spot_angle_deg, "spot: half-angle of its cone, degrees")
        .number("shadow_strength", &ShadowLight::strength,
                "how much of its light a fully shadowed pixel loses (0..1)")
        .vec3("light_colour", &ShadowLight::colour,
              "the light's colour, linear RGB 0..1: a shadow removes strength x colour of each "
              "channel");
    spec_.options.insert(spec_.options.end(), light_.specs().begin(), light_.specs().end());
    spec_.options.insert(spec_.options.end(), shadow_.specs().begin(), shadow_.specs().end());
  }
  OperatorPhase phase() const override { return OperatorPhase::kPerFrame; }

  size_t work_bytes_per_sample(const JobStep&) const override { return splat_bytes_per_sample(); }
  std::unique_ptr<UnitScratch> new_scratch() const override {
    return std::make_unique<SplatUnitScratch>();
  }

  bool has_view(const JobStep& s) const override { return view_camera_is_fixed(s); }
  bool view(const JobStep& s, const Capture* capture, int first, int last, int frame,
            Camera* out) const override {
    const std::string& name = s.text("camera");
    if (!view_camera_is_fixed(s)) return false;
    if (name != "orbit" && name != "path" && name != "matrix" &&
        (!capture || !capture->camera(name)))
      return false;
    *out = view_camera(s, capture, first, last, frame);
    return true;
  }

  Status check_step(const JobStep& s) const override {
    if (s.text("camera") == "path" && s.at("keyframes").keys.empty()) {
      return step_error(s, "keyframes", "camera = \"path\" needs keyframes");
    }
    if (!s.flag("exr") && !s.flag("png"))
      return step_error(s, "exr", "nothing to write (exr and png are both false)");
    for (const char* key : {"view", "ocio_config", "ocio_working_space"}) {
      if (s.text("display").empty() && !s.text(key).empty()) {
        return step_error(s, key,
                          "only means something with a display (set display, e.g. \"sRGB\")");
      }
    }
    for (const char* side : {"width", "height"}) {
      if (s.integer(side) < 0 || s.integer(side) > kMaxImageSide) {
        return step_error(s, side,
                          "must be 0 (the capture camera's) or 1 to " +
                              std::to_string(kMaxImageSide) + " pixels, not " +
                              std::to_string(s.integer(side)));
      }
    }
    if (!s.text("light").empty()) {  // the parser checked its name
      if (Eigen::Vector3d(s.vec("light_direction")[0], s.vec("light_direction")[1],
                          s.vec("light_direction")[2])
              .norm() == 0) {
        return step_error(s, "light_direction", "must not be zero");
      }
      for (double c : s.vec("light_colour")) {
        if (!(c >= 0 && c <= 1))
          return step_error(s, "light_colour", "each channel is 0 to 1 (linear)");
      }
      if (!(s.number("shadow_strength") >= 0 && s.number("shadow_strength") <= 1)) {
        return step_error(s, "shadow_strength", "must be between 0 and 1");
      }
      if (s.integer("shadow_map_size") < 16 || s.integer("shadow_map_size") > kMaxImageSide) {
        return step_error(s, "shadow_map_size", "must be 16 to " + std::to_string(kMaxImageSide));
      }
      if (s.integer("shadow_softness") < 0 || s.integer("shadow_softness") > 8) {
        return step_error(s, "shadow_softness", "must be 0 to 8 texels");
      }
      if (!(s.number("spot_angle") > 0 && s.number("spot_angle") < 90)) {
        return step_error(s, "spot_angle", "must be between 0 and 90 degrees");
      }
    }
    if (s.integer("video_crf") < 0 || s.integer("video_crf") > 51)
      return step_error(s, "video_crf", "must be 0 to 51");
    if (s.flag("video") && !s.flag("png")) {
      return step_error(s, "video", "the MP4 is encoded from the PNGs: set png = true");
    }
    if (!(s.number("fov") > 0 && s.number("fov") < 180)) {
      return step_error(s, "fov", "must be between 0 and 180 degrees");
    }
    if (!(s.number("cutoff") >= 1 && s.number("cutoff") <= 4)) {
      return step_error(s, "cutoff", "must be 1 to 4 standard deviations");
    }
    if (!(s.number("surface_radius") >= 0.5 && s.number("surface_radius") <= s.number("cutoff"))) {
      return step_error(s, "surface_radius", "must be from 0.5 standard deviations to the cutoff");
    }
    if (!(s.number("colour_power") >= 1 && s.number("colour_power") <= 4)) {
      return step_error(s, "colour_power", "must be 1 to 4");
    }
    if (!(s.number("view_power") >= 0 && s.number("view_power") <= 8)) {
      return step_error(s, "view_power", "must be 0 to 8");
    }
    return Status::ok();
  }

  Status check_inputs(const JobStep& s, CheckContext* ctx) const override {
    HV_RETURN_IF_ERROR(need_selection(s, "selection", *ctx));
    if (!s.text("display").empty()) {
      const Status d = check_display_transform(display_of(s, ctx->capture));
      if (!d.is_ok()) return step_error(s, "display", d.message());
    }
    const std::string& cam = s.text("camera");
    if (cam == "matrix")
      return view_camera(s, nullptr, 0, 0, 0).validate(s.where("K"), s.where("world_to_camera"));
    if (cam == "orbit" || cam == "path" || cam == "auto") return Status::ok();
    return need_capture_camera(s, "camera", ctx->capture);
  }

  // With evidence a cutout's slice holds every sample (run_unit tells them apart);
  // without, the runner reads the selection alone.
  std::string reads_selection(const JobStep& s) const override {
    return keeps_evidence(s) ? "" : s.text("selection");
  }

  size_t work_bytes(const JobStep& s, const Capture* capture) const override {
    const Camera* c = capture ? capture->camera(s.text("camera")) : nullptr;
    int w = 0, h = 0;
    view_size(s, c ? c->width : kDefaultViewWidth, c ? c->height : kDefaultViewHeight, &w, &h);
    const size_t shadow =
        s.text("light").empty() ? 0 : shadow_work_bytes(shadow_.read(s), light_kind(s));
    return static_cast<size_t>(w) * h *
               (kBytesPerPixel + (s.flag("exr") ? kExrThreadsBytesPerPixel : 0) +
                (shadow ? sizeof(float) : 0)) +
           shadow;
  }

  // The frame's image (and the camera it was seen through), as run_unit writes it; a
  // front end shows the same pixels (render_splat_image).
  Status render_image(const JobStep& s, const UnitContext& ctx,
                      const std::vector<SliceSample>& samples, Image* img, Camera* cam_out,
                      SplatStats* st, bool* cutout) const {
    SplatOptions so = splat_.read(s);
    so.threads =
        ctx.threads;  // the unit's share of the run's threads (the same pixels at any count)
    if (s.flag("view_dependent") && ctx.capture && ctx.per_frame_slice) {
      for (const CaptureCamera& cc : ctx.capture->cameras) {
        so.camera_centres.push_back(cc.camera.centre());
        so.depth_error.push_back(cc.camera.depth_error);
      }
      so.object_to_capture = ctx.store->objects();
      if (ctx.more_objects)
        so.object_to_capture.insert(so.object_to_capture.end(), ctx.more_objects->begin(),
                                    ctx.more_objects->end());
    }
    // A cutout: the slice holds every sample, the selection's drawn and the rest kept as
    // evidence of free space (render/splat.h).
    if (!s.text("selection").empty() && keeps_evidence(s)) {
      HV_RETURN_IF_ERROR(selection_mask(*ctx.store, s.text("selection"), &so.draw_selection));
    }
    const Camera cam = render_camera(s, ctx, samples, so);
    so.keep_nearest_depth = !s.text("light").empty();
    splat_render(samples, cam, so, img, st,
                 ctx.scratch ? &static_cast<SplatUnitScratch*>(ctx.scratch)->splat : nullptr);
    if (!s.text("light").empty()) {
      ShadowLight light = light_.read(s);
      light.kind = light_kind(s);
      apply_shadows(samples, cam, light, shadow_.read(s), so, img);
    }
    *cam_out = cam;
    *cutout = so.draw_selection != 0;
    return Status::ok();
  }

  Status run_unit(const JobStep& s, const UnitContext& ctx, const std::vector<SliceSample>& samples,
                  UnitResult* out) const override {
    Image img;
    SplatStats st;
    Camera cam;
    bool cutout = false;
    HV_RETURN_IF_ERROR(render_image(s, ctx, samples, &img, &cam, &st, &cutout));
    out->fragments = st.fragments;
    if (cutout) out->samples = st.splats;  // the cutout's, not its evidence
    const std::string base = expand_frame_pattern(s.text("output"), ctx.frame);
    const FrameCompression files = files_.read(s);
    if (s.flag("exr")) {
      ExrMetadata meta;
      meta.camera = &cam;
      meta.fps = ctx.store->options().grid.fps;
      HV_RETURN_IF_ERROR(write_exr(img, base + ".exr", ctx.env, ctx.threads, files.exr, meta));
      out->outputs.push_back(base + ".exr");
    }
    if (s.flag("png")) {
      const DisplayTransform display = display_of(s, ctx.capture);
      HV_RETURN_IF_ERROR(write_png(img, base + ".png", ctx.env, &display, files.png));
      out->outputs.push_back(base + ".png");
    }
    return Status::ok();
  }

  std::vector<std::string> output_files(const JobStep& s, int frame) const override {
    const std::string base = expand_frame_pattern(s.text("output"), frame);
    std::vector<std::string> files;
    if (s.flag("exr")) files.push_back(base + ".exr");
    if (s.flag("png")) files.push_back(base + ".png");
    return files;
  }

  std::vector<std::string> finish_files(const JobStep& s) const override {
    if (!s.flag("video") || !s.flag("png")) return {};
    std::string pattern, stem;
    video_names(s.text("output"), &pattern, &stem);
    return {stem + ".mp4"};
  }

  Status after_frames(const JobStep& s, const FinishContext& ctx,
                      StepReport* report) const override {
    if (!s.flag("video") || !s.flag("png") || ctx.shards > 1 || !ctx.per_frame_slice)
      return Status::ok();
    if (run_program({"ffmpeg", "-version"}, true) != 0) {
      spdlog::warn("{}: ffmpeg is not installed, no MP4 written (apt-get install ffmpeg)",
                   s.where("video"));
      return Status::ok();
    }
    std::string pattern, stem;
    video_names(s.text("output"), &pattern, &stem);
    const std::string mp4 = stem + ".mp4";
    // The rate as a fraction (24000/1001, not 23.976000's 2997/125).
    int64_t rn = 0, rd = 1;
    frame_rate_rational(ctx.fps, &rn, &rd);
    const std::string rate = std::to_string(rn) + "/" + std::to_string(rd);
    // No shell: every argument is passed as it is (a ' or $ in a path is just a character).
    const std::vector<std::string> argv = {
        "ffmpeg", "-y", "-loglevel", "error", "-framerate", rate, "-start_number",
        std::to_string(ctx.first), "-i", pattern + ".png", "-frames:v",
        std::to_string(ctx.last - ctx.first + 1),
        // sRGB frames to BT.709 Y'CbCr, tagged as such (players assume BT.709 for HD and
        // would shift colours of an untagged BT.601 stream); transfer: the sRGB curve.
        "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2,scale=out_color_matrix=bt709:out_range=tv", "-c:v",
        "libx264", "-crf", std::to_string(s.integer("video_crf")), "-pix_fmt", "yuv420p",
        "-colorspace", "bt709", "-color_primaries", "bt709", "-color_trc", "iec61966-2-1",
        "-color_range", "tv", "-f", "mp4", mp4 + ".tmp"};
    if (run_program(argv, false) != 0) {
      ctx.env->remove_file(mp4 + ".tmp").ignore_error();
      return step_error(s, "video", "ffmpeg failed to encode " + mp4);
    }
    HV_RETURN_IF_ERROR(publish_output(mp4 + ".tmp", mp4, ctx.env));
    report->outputs.push_back(mp4);
    return Status::ok();
  }

 private:
  // The free-space rule needs the view weighting's capture cameras: without them the
  // evidence would be read for nothing.
  static bool keeps_evidence(const JobStep& s) {
    return s.flag("evidence") && s.flag("view_dependent");
  }
  // The step's display transform; the config and working space default to job.capture's.
  static DisplayTransform display_of(const JobStep& s, const Capture* capture) {
    DisplayTransform t{s.text("ocio_config"), s.text("ocio_working_space"), s.text("display"),
                       s.text("view")};
    if (t.config.empty() && capture) t.config = capture->ocio_config_file();
    if (t.working.empty() && capture && s.text("ocio_config").empty())
      t.working = capture->ocio_working_space;
    return t;
  }
  static ShadowLight::Kind light_kind(const JobStep& s) {
    const std::string& l = s.text("light");
    return l == "spot"    ? ShadowLight::Kind::kSpot
           : l == "point" ? ShadowLight::Kind::kPoint
                          : ShadowLight::Kind::kDirectional;
  }
  static Camera render_camera(const JobStep& s, const UnitContext& ctx,
                              const std::vector<SliceSample>& samples, const SplatOptions& so) {
    if (view_camera_is_fixed(s)) return view_camera(s, ctx.capture, ctx.first, ctx.last, ctx.frame);
    int w = 0, h = 0;
    view_size(s, kDefaultViewWidth, kDefaultViewHeight, &w, &h);
    Bounds4 b;
    for (const SliceSample& x : samples) {
      if (!so.draws(x)) continue;
      const float p[4] = {x.position[0], x.position[1], x.position[2], 0};
      b.extend(p);
    }
    if (b.empty()) b.extend(std::array<float, 4>{0, 0, 0, 0}.data());
    // A line slice's 3D space is (along the line, into the view, time): look into it.
    return frame_bounds(b, w, h, s.number("fov"), ctx.slice->text("kind") == "line" ? 1 : -1);
  }

  OptionBinding<SplatOptions> splat_;
  OptionBinding<ShadowOptions> shadow_;
  OptionBinding<ShadowLight> light_;
  OptionBinding<FrameCompression> files_;
};

}  // namespace

const Operator* splat_operator() {
  static const SplatOp op;
  return &op;
}

Status render_splat_image(const JobStep& step, const UnitContext& ctx,
                          const std::vector<SliceSample>& samples, Image* image, Camera* camera) {
  SplatStats st;
  bool cutout = false;
  return static_cast<const SplatOp*>(splat_operator())
      ->render_image(step, ctx, samples, image, camera, &st, &cutout);
}

}  // namespace hv
