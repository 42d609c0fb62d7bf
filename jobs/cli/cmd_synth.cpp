// hv synth: write a deterministic synthetic capture.
#include <cstdio>

#include "ingest/synth/props.h"
#include "ingest/synth/synth.h"
#include "jobs/cli/commands.h"
#include "jobs/system/progress.h"

namespace hv::cli {

void add_synth(CLI::App& app, int* rc) {
  auto* cmd = app.add_subcommand(
      "synth", "Synthesise a calibrated multi-camera capture (ground truth included)");
  auto opt = std::make_shared<SynthOptions>();
  auto out = std::make_shared<std::string>();
  cmd->add_option("OUT_DIR", *out, "Folder to write capture.toml and camN/ images into")
      ->required();
  cmd->add_option("--seed", opt->seed, "Random seed (same seed, same files)")
      ->capture_default_str();
  auto scene = std::make_shared<std::string>("room");
  cmd->add_option("--scene", *scene,
                  "room (a table, a ball, the walking figure) or lounge (a sofa, a plant, a "
                  "rolling ball, no figure)")
      ->check(CLI::IsMember({"room", "lounge"}))
      ->capture_default_str();
  cmd->add_option("--cameras", opt->cameras, "Number of cameras on the arc")->capture_default_str();
  cmd->add_option("--width", opt->width, "Image width in pixels")->capture_default_str();
  cmd->add_option("--height", opt->height, "Image height in pixels")->capture_default_str();
  cmd->add_option("--frames", opt->frames, "Number of frames")->capture_default_str();
  cmd->add_option("--fps", opt->fps, "Frames per second")->capture_default_str();
  cmd->add_option("--arc", opt->arc_deg, "Arc the cameras span, degrees")->capture_default_str();
  cmd->add_option("--depth-noise", opt->depth_noise,
                  "Depth noise sigma at 1 m, metres (grows with z^2)")
      ->capture_default_str();
  cmd->add_option("--colour-noise", opt->colour_noise, "Colour noise sigma, 8-bit levels")
      ->capture_default_str();
  cmd->add_option("--holes", opt->hole_fraction, "Fraction of pixels without depth")
      ->capture_default_str();
  auto depth_8bit = std::make_shared<std::string>();
  cmd->add_option("--depth-8bit", *depth_8bit,
                  "NEAR:FAR metres: write depth as MSR's 8-bit inverse depth between those planes "
                  "(e.g. 1.5:8)");
  cmd->add_option("--flying-pixels", opt->flying_pixels,
                  "Share of depth-edge pixels given a depth between the two surfaces (0-1)")
      ->capture_default_str();
  cmd->add_option(
         "--exposure-spread", opt->exposure_spread,
         "Cameras' exposures spread over 1 -/+ this (first to last camera), for colour balance")
      ->capture_default_str();
  cmd->add_option("--supersample", opt->supersample,
                  "Colour integrated over an N x N grid of rays a pixel, as a sensor integrates "
                  "light (anti-aliased edges, mixed silhouette pixels); depth and ids stay the "
                  "pixel centre's")
      ->check(CLI::Range(1, 16))
      ->capture_default_str();
  cmd->add_option("--truth-views", opt->truth_views,
                  "Also write ground-truth views no camera of the capture has, at every frame, "
                  "into OUT_DIR/truth/ with their manifest truth/views.toml: midway (between "
                  "neighbouring cameras), above (over the rig), dolly (closer in); comma list")
      ->delimiter(',')
      ->check(CLI::IsMember({"midway", "above", "dolly"}));
  cmd->add_option("--threads", opt->threads, "Worker threads (0: all cores)")
      ->check(CLI::Range(0, 4096))
      ->capture_default_str();
  auto quiet = std::make_shared<bool>(false);
  cmd->add_flag("-q,--quiet", *quiet, "No progress output");
  auto props = std::make_shared<bool>(false);
  cmd->add_flag("--props", *props,
                "Also write compositing media into OUT_DIR/props: a textured teapot (OBJ, MTL, "
                "PNG), a poster and "
                "a 50-frame clip (frame-0000.png ...), for docs/examples/fig10-12.toml");
  cmd->callback([=] {
    opt->scene = *scene == "lounge" ? SynthScene::kLounge : SynthScene::kRoom;
    SynthOptions o = *opt;
    if (!depth_8bit->empty() &&
        std::sscanf(depth_8bit->c_str(), "%lf:%lf", &o.depth_8bit_near, &o.depth_8bit_far) != 2) {
      *rc = report_error("synth",
                         Status::invalid_argument("--depth-8bit: '" + *depth_8bit +
                                                  "' must be NEAR:FAR in metres, e.g. 1.5:8"));
      return;
    }
    Progress bar("synth", *quiet);
    o.on_progress = [&](int done, int total) { bar.update(done, total, "images"); };
    Capture capture;
    Status s = synthesise(o, *out, &capture);
    if (!s.is_ok()) {
      bar.interrupt();
      *rc = report_error("synth", s);
      return;
    }
    std::printf("wrote %s: %d cameras, %d frames of %dx%d\n", capture.path.c_str(), opt->cameras,
                opt->frames, opt->width, opt->height);
    if (!o.truth_views.empty()) {
      Capture truth;
      s = load_capture(*out + "/truth/views.toml", &truth);
      if (!s.is_ok()) {
        *rc = report_error("synth", s);
        return;
      }
      std::printf("wrote %s: %zu ground-truth views (%s)\n", truth.path.c_str(),
                  truth.cameras.size(), truth.camera_names().c_str());
    }
    if (*props) {
      SynthProps p;
      s = write_synth_props(*out + "/props", &p);
      if (!s.is_ok()) {
        *rc = report_error("synth", s);
        return;
      }
      std::printf("wrote %s, %s and %s (%d frames)\n", p.teapot.c_str(), p.poster.c_str(),
                  p.clip.c_str(), p.clip_frames);
    }
  });
}

}  // namespace hv::cli
