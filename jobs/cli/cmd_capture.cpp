// hv capture import-msr: MSR 3D video calibration + images -> capture manifest.
// hv capture balance: per-camera colour balance from overlapping samples -> the manifest.
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "ingest/ingest.h"
#include "jobs/cli/commands.h"

namespace hv::cli {

namespace {

// The capture's file patterns made relative to the folder of the manifest `dest` it is
// about to be written as, so the capture moves (to farm storage, say) as one folder.
void rebase_patterns(const std::string& dest, Capture* c) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path parent = fs::path(dest).parent_path();
  const fs::path base =
      fs::weakly_canonical(fs::absolute(parent.empty() ? fs::path(".") : parent, ec), ec);
  if (ec) return;
  for (CaptureCamera& cc : c->cameras) {
    for (std::string* p : {&cc.colour, &cc.depth, &cc.ids}) {
      if (p->empty()) continue;
      const fs::path abs = fs::weakly_canonical(
          fs::path(*p).is_absolute() ? fs::path(*p) : fs::path(c->dir) / *p, ec);
      const fs::path rel = abs.lexically_relative(base);
      if (!ec && !rel.empty()) *p = rel.string();
    }
  }
  c->dir = base.string();
}

void add_capture_balance(CLI::App& cap, int* rc) {
  auto* bal = cap.add_subcommand("balance",
                                 "Estimate each camera's colour gain and offset from the surfaces "
                                 "cameras share, and write them into "
                                 "the manifest (colour_gain, colour_offset); ingest applies them "
                                 "(docs/ingest.md, \"Colour balance\")");
  auto path = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto json = std::make_shared<std::string>();
  auto dry = std::make_shared<bool>(false);
  auto opt = std::make_shared<ColourBalanceOptions>();
  bal->add_option("CAPTURE", *path, "Capture manifest")->required();
  bal->add_option("-o,--output", *out, "Manifest to write (default: CAPTURE itself)");
  bal->add_option("--frames", opt->frames,
                  "Frames to pair samples in (default: first, middle, last)")
      ->delimiter(',');
  bal->add_option("--reference", opt->reference,
                  "Camera kept as it is (default: the cameras' mean)");
  bal->add_option("--radius", opt->radius_m, "Pairing distance, metres")->capture_default_str();
  bal->add_option("--json", *json, "Also write the gains, offsets and figures to this JSON file");
  bal->add_flag("--dry-run", *dry, "Print the balance, write nothing");
  bal->callback([=] {
    Capture c;
    Status s = load_capture(*path, &c);
    ColourBalanceReport report;
    if (s.is_ok()) {
      for (CaptureCamera& cc : c.cameras) {  // estimated from the footage as captured
        cc.colour_gain = {1, 1, 1};
        cc.colour_offset = {0, 0, 0};
      }
      s = estimate_colour_balance(c, *opt, &report);
    }
    const std::string dest = out->empty() ? *path : *out;
    if (s.is_ok() && !*dry) {
      rebase_patterns(dest, &c);
      set_colour_balance(report, &c);
      s = save_capture(c, dest);
    }
    if (s.is_ok() && !json->empty()) {
      std::ofstream f(*json);
      f << report.to_json() << "\n";
      if (!f) s = Status::io_error(*json + ": cannot write");
    }
    if (!s.is_ok()) {
      *rc = report_error("capture balance", s);
      return;
    }
    std::printf("%-12s %9s  %-26s %s\n", "camera", "pairs", "gain (r, g, b)",
                "offset (r, g, b), linear");
    for (const CameraBalance& b : report.cameras) {
      std::printf("%-12s %9llu  %.4f %.4f %.4f      %+.4f %+.4f %+.4f\n", b.camera.c_str(),
                  static_cast<unsigned long long>(b.pairs), b.gain[0], b.gain[1], b.gain[2],
                  b.offset[0], b.offset[1], b.offset[2]);
    }
    std::printf(
        "paired samples differ by %.2f levels RMS as captured, %.2f balanced (%llu pairs, %.1f "
        "s)%s%s\n",
        report.rms_before, report.rms_after, static_cast<unsigned long long>(report.pairs),
        report.seconds, *dry ? "" : "; wrote ", *dry ? "" : dest.c_str());
  });
}

}  // namespace

void add_capture(CLI::App& app, int* rc) {
  auto* cap = app.add_subcommand(
      "capture", "Capture manifests: import other layouts, balance the cameras' colour");
  cap->require_subcommand(1);
  auto* msr = cap->add_subcommand(
      "import-msr", "Write a manifest for MSR 3D video footage (calibParams + camC/ folders)");
  auto opt = std::make_shared<MsrImportOptions>();
  auto out = std::make_shared<std::string>("capture.toml");
  auto frames = std::make_shared<std::string>();
  msr->add_option("CALIB", opt->calib_path, "calibParams-*.txt file")
      ->required()
      ->check(CLI::ExistingFile);
  msr->add_option("--images", opt->image_root,
                  "Folder holding cam0/, cam1/ ... (default: CALIB's folder)");
  msr->add_option("--cameras", opt->cameras, "Camera indices to keep (default: all)")
      ->delimiter(',');
  msr->add_option("--frames", *frames,
                  "Frame range FIRST:LAST (default: every frame all cameras have)");
  msr->add_option("--min-z", opt->min_z,
                  "MinZ of the depth quantisation (Breakdancers 44, Ballet 42)")
      ->capture_default_str();
  msr->add_option("--max-z", opt->max_z,
                  "MaxZ of the depth quantisation (Breakdancers 120, Ballet 130)")
      ->capture_default_str();
  msr->add_option("--fps", opt->fps, "Frame rate")->capture_default_str();
  msr->add_option("--units-per-metre", opt->units_per_metre,
                  "Scene units per metre (MSR leaves it undocumented)")
      ->capture_default_str();
  msr->add_option(
         "--depth-error", opt->depth_error,
         "Each camera's depth_error: the depth's std-dev as a fraction of distance (0: trusted)")
      ->check(CLI::Range(0.0, 0.5))
      ->capture_default_str();
  msr->add_option("-o,--output", *out, "Manifest to write")->capture_default_str();
  msr->callback([=] {
    if (!frames->empty()) {
      if (std::sscanf(frames->c_str(), "%d:%d", &opt->first_frame, &opt->last_frame) != 2 ||
          opt->first_frame < 0 || opt->last_frame < opt->first_frame) {
        *rc = report_error("capture import-msr", Status::invalid_argument("--frames '" + *frames +
                                                                          "' must be FIRST:LAST"));
        return;
      }
    }
    Capture c;
    Status s = import_msr(*opt, &c);
    if (s.is_ok()) {
      rebase_patterns(*out, &c);
      s = save_capture(c, *out);
    }
    if (!s.is_ok()) {
      *rc = report_error("capture import-msr", s);
      return;
    }
    std::printf("wrote %s: %zu cameras, frames %d..%d\n", out->c_str(), c.cameras.size(),
                c.first_frame, c.last_frame);
  });
  add_capture_balance(*cap, rc);
}

}  // namespace hv::cli
