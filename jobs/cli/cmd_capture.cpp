// hv capture import-msr: MSR 3D video calibration + images -> capture manifest.
#include <cstdio>
#include <filesystem>

#include "ingest/ingest.h"
#include "jobs/cli/commands.h"

namespace hv::cli {

void add_capture(CLI::App& app, int* rc) {
  auto* cap = app.add_subcommand("capture", "Capture manifests: import other layouts");
  cap->require_subcommand(1);
  auto* msr = cap->add_subcommand("import-msr", "Write a manifest for MSR 3D video footage (calibParams + camC/ folders)");
  auto opt = std::make_shared<MsrImportOptions>();
  auto out = std::make_shared<std::string>("capture.toml");
  auto frames = std::make_shared<std::string>();
  msr->add_option("CALIB", opt->calib_path, "calibParams-*.txt file")->required()->check(CLI::ExistingFile);
  msr->add_option("--images", opt->image_root, "Folder holding cam0/, cam1/ ... (default: CALIB's folder)");
  msr->add_option("--cameras", opt->cameras, "Camera indices to keep (default: all)")->delimiter(',');
  msr->add_option("--frames", *frames, "Frame range FIRST:LAST (default: every frame all cameras have)");
  msr->add_option("--min-z", opt->min_z, "MinZ of the depth quantisation (Breakdancers 44, Ballet 42)")
      ->capture_default_str();
  msr->add_option("--max-z", opt->max_z, "MaxZ of the depth quantisation (Breakdancers 120, Ballet 130)")
      ->capture_default_str();
  msr->add_option("--fps", opt->fps, "Frame rate")->capture_default_str();
  msr->add_option("--units-per-metre", opt->units_per_metre, "Scene units per metre (MSR leaves it undocumented)")
      ->capture_default_str();
  msr->add_option("-o,--output", *out, "Manifest to write")->capture_default_str();
  msr->callback([=] {
    if (!frames->empty()) {
      if (std::sscanf(frames->c_str(), "%d:%d", &opt->first_frame, &opt->last_frame) != 2 ||
          opt->first_frame < 0 || opt->last_frame < opt->first_frame) {
        *rc = report_error("capture import-msr",
                           Status::invalid_argument("--frames '" + *frames + "' must be FIRST:LAST"));
        return;
      }
    }
    Capture c;
    Status s = import_msr(*opt, &c);
    if (s.is_ok()) {
      // Image paths relative to the manifest's own folder, so the capture can be moved
      // (to farm storage, say) as one folder.
      namespace fs = std::filesystem;
      std::error_code ec;
      const fs::path parent = fs::path(*out).parent_path();
      const fs::path base = fs::weakly_canonical(fs::absolute(parent.empty() ? fs::path(".") : parent, ec), ec);
      for (CaptureCamera& cc : c.cameras) {
        for (std::string* p : {&cc.colour, &cc.depth}) {
          const fs::path rel = fs::path(*p).lexically_relative(base);
          if (!ec && !rel.empty()) *p = rel.string();
        }
      }
      if (!ec) c.dir = base.string();
      s = save_capture(c, *out);
    }
    if (!s.is_ok()) {
      *rc = report_error("capture import-msr", s);
      return;
    }
    std::printf("wrote %s: %zu cameras, frames %d..%d\n", out->c_str(), c.cameras.size(),
                c.first_frame, c.last_frame);
  });
}

}  // namespace hv::cli
