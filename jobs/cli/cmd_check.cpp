// hv check: fsck for a store (store/check.h). Exit 0 when every byte the store names
// verifies, 5 (damaged) otherwise; each problem names its file and offset.
#include <cstdio>

#include "jobs/cli/commands.h"
#include "jobs/system/progress.h"
#include "store/check.h"

namespace hv::cli {

int run_repair(const std::string& path) {
  RepairReport rep;
  Status s = Store::repair(Env::posix(), path, &rep);
  for (const std::string& d : rep.damage) std::printf("skipped: %s\n", d.c_str());
  for (const std::string& d : rep.dropped) std::printf("dropped: %s\n", d.c_str());
  if (!s.is_ok()) return report_error("check", s.with_context("cannot repair"));
  std::printf(
      "%s: repaired; %s is the live manifest now (the damaged one and every segment were kept)\n",
      path.c_str(), rep.manifest_written.c_str());
  return 0;
}

int run_check(const std::string& path, bool as_json, bool quiet, bool repair) {
  CheckReport rep;
  Progress bar("check", quiet || as_json);
  Status s = check_store(Env::posix(), path, &rep, [&](uint64_t done, uint64_t total) {
    bar.update(static_cast<long>(done), static_cast<long>(total), "blocks");
  });
  if (!s.is_ok()) {
    bar.interrupt();
    return report_error("check", s);
  }
  if (as_json) {
    std::printf("%s\n", rep.to_json().c_str());
  } else {
    bar.finish(std::to_string(rep.blocks_checked) + " blocks, " +
               std::to_string(rep.samples_checked) + " hypersurfels in " +
               std::to_string(rep.segments_checked) + " segments");
    for (const std::string& n : rep.notes) std::printf("note: %s\n", n.c_str());
    for (const std::string& p : rep.problems) std::printf("damaged: %s\n", p.c_str());
    std::printf("%s: %s\n", path.c_str(),
                rep.ok() ? "ok" : (std::to_string(rep.problems.size()) + " problems").c_str());
  }
  if (rep.ok()) return 0;
  if (repair) {
    const int rc = run_repair(path);
    if (rc != 0) return rc;
    s = check_store(Env::posix(), path, &rep);
    if (!s.is_ok()) return report_error("check", s);
    for (const std::string& p : rep.problems) std::printf("still damaged: %s\n", p.c_str());
    if (rep.ok()) {
      std::printf("%s: ok after repair\n", path.c_str());
      return 0;
    }
  }
  if (!as_json) {
    std::fprintf(stderr, "hv check: error: %s is damaged (%zu problems, listed above)\n",
                 path.c_str(), rep.problems.size());
  }
  return exit_code(Status::corruption(""));
}

void add_check(CLI::App& app, int* rc) {
  auto* cmd = app.add_subcommand(
      "check", "Verify a store: replay its manifest, read and checksum every block");
  auto path = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  auto quiet = std::make_shared<bool>(false);
  auto repair = std::make_shared<bool>(false);
  cmd->add_option("STORE", *path, "Store folder")->required();
  cmd->add_flag("--repair", *repair,
                "If damaged: write every intact transaction into a new manifest (removes nothing)");
  cmd->add_flag("--json", *json, "Machine-readable report: ok, problems, notes, counts");
  cmd->add_flag("-q,--quiet", *quiet, "No progress output");
  cmd->callback([=] { *rc = run_check(*path, *json, *quiet, *repair); });
}

}  // namespace hv::cli
