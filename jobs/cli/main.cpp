// hv: out-of-core editing of 3D video (GPL-3.0-or-later). Entry point of the CLI.
#include <cstdio>

#include "jobs/cli/commands.h"

namespace hv::cli {

int exit_code(const Status& s) {
  switch (s.code()) {
    case StatusCode::kOk: return 0;
    case StatusCode::kIOError: return 3;
    case StatusCode::kBusy: return 4;
    case StatusCode::kCorruption: return 5;
    default: return 1;
  }
}

int report_error(const std::string& command, const Status& s) {
  std::fprintf(stderr, "hv %s: error: %s\n", command.c_str(), s.message().c_str());
  return exit_code(s);
}

}  // namespace hv::cli

int main(int argc, char** argv) {
  CLI::App app{
      "hv: post-production of 3D video as an out-of-core batch processor.\n"
      "Captures (calibrated depth + colour) are ingested into a spacetime tile store of\n"
      "4D hypersurfels. Run 'hv demo' for an end-to-end run on synthetic footage.",
      "hv"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "hv 0.1.0 (store format 2, reads 1)");
  int rc = 0;
  hv::cli::add_synth(app, &rc);
  hv::cli::add_capture(app, &rc);
  hv::cli::add_ingest(app, &rc);
  hv::cli::add_info(app, &rc);
  hv::cli::add_check(app, &rc);
  hv::cli::add_demo(app, &rc);
  hv::cli::add_run(app, &rc);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  return rc;
}
