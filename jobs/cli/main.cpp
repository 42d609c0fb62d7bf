// hv: out-of-core editing of 3D video (GPL-3.0-or-later). Entry point of the CLI.
#include <cstdio>
#include <new>

#include "jobs/cli/commands.h"
#include "jobs/system/huge_pages.h"
#include "store/base/log.h"

namespace hv::cli {

int exit_code(const Status& s) {
  switch (s.code()) {
    case StatusCode::kOk:
      return 0;
    case StatusCode::kIOError:
      return 3;
    case StatusCode::kBusy:
      return 4;
    case StatusCode::kCorruption:
      return 5;
    case StatusCode::kOutOfMemory:
      return 6;
    default:
      return 1;
  }
}

int report_error(const std::string& command, const Status& s) {
  std::fprintf(stderr, "hv %s: error: %s\n", command.c_str(), s.message().c_str());
  return exit_code(s);
}

}  // namespace hv::cli

int main(int argc, char** argv) {
  if (hv::wants_huge_pages(argc, argv))
    hv::reexec_with_huge_pages(argv);  // jobs/system/huge_pages.h
  CLI::App app{
      "hv: post-production of 3D video as an out-of-core batch processor.\n"
      "Captures (calibrated depth + colour) are ingested into a spacetime tile store of\n"
      "4D hypersurfels. Run 'hv demo' for an end-to-end run on synthetic footage.",
      "hv"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "hv 0.1.0 (store format " +
                                        std::to_string(hv::kStoreFormatVersion) + ", reads " +
                                        std::to_string(hv::kOldestStoreFormatVersion) + " to " +
                                        std::to_string(hv::kStoreFormatVersion) + ")");
  // Any command: hv --log-level info run JOB, or hv run JOB --log-level info.
  app.fallthrough();
  std::string log_level = "warn";
  app.add_option("--log-level", log_level,
                 "What to log on stderr: error, warn (default), info (steps, commits, cuts) or "
                 "debug (units, segments)")
      ->check(CLI::IsMember(hv::log_levels()))
      ->each([](const std::string& level) {
        hv::set_log_level(level).ignore_error();
      });  // IsMember checked it
  hv::set_log_level("warn").ignore_error();
  int rc = 0;
  hv::cli::add_synth(app, &rc);
  hv::cli::add_capture(app, &rc);
  hv::cli::add_ingest(app, &rc);
  hv::cli::add_info(app, &rc);
  hv::cli::add_check(app, &rc);
  hv::cli::add_log(app, &rc);
  hv::cli::add_revert(app, &rc);
  hv::cli::add_compact(app, &rc);
  hv::cli::add_demo(app, &rc);
  hv::cli::add_run(app, &rc);
  hv::cli::add_submit(app, &rc);
  hv::cli::add_serve(app, &rc);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // Usage errors read like every other error: "hv COMMAND: error: ...", exit 2.
    std::string command = "hv";
    for (const CLI::App* sub = &app; sub;) {
      const auto subs = sub->get_subcommands();
      sub = subs.empty() ? nullptr : subs.front();
      if (sub) command += " " + sub->get_name();
    }
    std::fprintf(stderr, "%s: error: %s (%s --help lists the options)\n", command.c_str(), e.what(),
                 command.c_str());
    return 2;
  } catch (const std::bad_alloc&) {  // outside the pipelines, which report it as a Status
    return hv::cli::report_error(argc > 1 ? argv[1] : "", hv::Status::out_of_memory("hv"));
  }
  return rc;
}
