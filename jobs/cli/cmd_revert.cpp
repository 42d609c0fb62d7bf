// hv revert: undo to an earlier version. The revert is itself a new version (hv log
// lists it), so it can be undone in turn; nothing is removed (hv compact does that).
#include <cstdio>
#include <nlohmann/json.hpp>

#include "jobs/cli/commands.h"
#include "jobs/history.h"
#include "store/env.h"

namespace hv::cli {
namespace {

int run_revert(const std::string& path, uint64_t to, bool as_json) {
  RevertResult r;
  const Status s = revert_store(Env::posix(), path, to, &r);
  if (!s.is_ok()) return report_error("revert", s);
  const uint64_t from = r.previous;
  if (as_json) {
    std::printf("%s\n",
                nlohmann::json{
                    {"store", path}, {"version", r.version}, {"reads_as", to}, {"previous", from}}
                    .dump(2)
                    .c_str());
  } else {
    std::printf("%s: version %llu reads as version %llu (undo with: hv revert %s %llu)\n",
                path.c_str(), static_cast<unsigned long long>(r.version),
                static_cast<unsigned long long>(to), path.c_str(),
                static_cast<unsigned long long>(from));
  }
  return 0;
}

}  // namespace

void add_revert(CLI::App& app, int* rc) {
  auto* cmd = app.add_subcommand("revert",
                                 "Undo: make a new version that reads as an earlier one (hv log "
                                 "lists them; nothing is removed)");
  auto store = std::make_shared<std::string>();
  auto to = std::make_shared<uint64_t>(0);
  auto as_json = std::make_shared<bool>(false);
  cmd->add_option("STORE", *store, "Store folder")->required();
  cmd->add_option("VERSION", *to, "The version to go back to")
      ->required()
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--json", *as_json, "Print the result as JSON");
  cmd->callback([=] { *rc = run_revert(*store, *to, *as_json); });
}

}  // namespace hv::cli
