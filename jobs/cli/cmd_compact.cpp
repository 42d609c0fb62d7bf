// hv compact: drop versions older than the newest N and free the bytes only they used.
#include <cstdio>
#include <nlohmann/json.hpp>

#include "jobs/cli/commands.h"
#include "store/store.h"

namespace hv::cli {
namespace {

int run_compact(const std::string& path, uint64_t keep, bool as_json) {
  std::unique_ptr<Store> store;
  Status s = Store::open(Env::posix(), path, OpenMode::kWriter, 1 << 20, &store);
  CompactReport rep;
  if (s.is_ok()) s = store->compact(keep, &rep);
  if (!s.is_ok()) return report_error("compact", s);
  if (as_json) {
    std::printf("%s\n", nlohmann::json{{"store", path},
                                       {"version", store->version()},
                                       {"oldest_before", rep.oldest_before},
                                       {"oldest_after", rep.oldest_after},
                                       {"segments_removed", rep.segments_removed},
                                       {"bytes_freed", rep.bytes_freed}}
                            .dump(2)
                            .c_str());
  } else if (rep.oldest_after == rep.oldest_before) {
    std::printf("%s: nothing to drop (versions %llu to %llu are kept)\n", path.c_str(),
                static_cast<unsigned long long>(rep.oldest_before), static_cast<unsigned long long>(store->version()));
  } else {
    std::printf("%s: versions %llu to %llu dropped, %llu to %llu kept; %llu segment%s removed, %.1f MiB freed\n",
                path.c_str(), static_cast<unsigned long long>(rep.oldest_before),
                static_cast<unsigned long long>(rep.oldest_after - 1),
                static_cast<unsigned long long>(rep.oldest_after), static_cast<unsigned long long>(store->version()),
                static_cast<unsigned long long>(rep.segments_removed), rep.segments_removed == 1 ? "" : "s",
                rep.bytes_freed / 1048576.0);
  }
  return 0;
}

}  // namespace

void add_compact(CLI::App& app, int* rc) {
  auto* cmd = app.add_subcommand(
      "compact", "Drop versions older than the newest --keep and free the disk space only they used");
  auto store = std::make_shared<std::string>();
  auto keep = std::make_shared<uint64_t>(1);
  auto as_json = std::make_shared<bool>(false);
  cmd->add_option("STORE", *store, "Store folder")->required();
  cmd->add_option("--keep", *keep, "How many of the newest versions stay readable")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_flag("--json", *as_json, "Print the result as JSON");
  cmd->callback([=] { *rc = run_compact(*store, *keep, *as_json); });
}

}  // namespace hv::cli
