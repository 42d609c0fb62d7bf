// hv compact: drop versions older than the newest N and free the bytes only they used;
// it says what it frees (versions, samples, segments, bytes), and --dry-run only says it.
#include <cstdio>
#include <nlohmann/json.hpp>

#include "jobs/cli/commands.h"
#include "store/store.h"

namespace hv::cli {
namespace {

int run_compact(const std::string& path, uint64_t keep, bool dry_run, bool as_json) {
  std::unique_ptr<Store> store;
  // A dry run takes no lock and writes nothing; it reads the history a writer would.
  Status s = dry_run ? Store::open_with_history(Env::posix(), path, 1 << 20, &store)
                     : Store::open(Env::posix(), path, OpenMode::kWriter, 1 << 20, &store);
  CompactReport rep;
  if (s.is_ok()) s = store->compact(keep, &rep, dry_run);
  if (!s.is_ok()) return report_error("compact", s);
  const bool dropped = rep.oldest_after != rep.oldest_before;
  const auto u = [](uint64_t v) { return static_cast<unsigned long long>(v); };
  if (as_json) {
    std::printf("%s\n", nlohmann::json{{"store", path},
                                       {"dry_run", dry_run},
                                       {"version", store->version()},
                                       {"oldest_before", rep.oldest_before},
                                       {"oldest_after", rep.oldest_after},
                                       {"versions_dropped", rep.oldest_after - rep.oldest_before},
                                       {"samples_freed", rep.samples_freed},
                                       {"segments_removed", rep.segments_removed},
                                       {"bytes_freed", rep.bytes_freed}}
                            .dump(2)
                            .c_str());
  } else if (!dropped) {
    std::printf("%s: nothing to drop (versions %llu to %llu are kept)\n", path.c_str(),
                u(rep.oldest_before), u(store->version()));
  } else {
    const auto range = [](uint64_t a, uint64_t b) {
      return a == b ? "version " + std::to_string(a)
                    : "versions " + std::to_string(a) + " to " + std::to_string(b);
    };
    const bool one = rep.oldest_after - 1 == rep.oldest_before;
    std::printf("%s: %s %s, %s kept; %llu segment%s %s (%llu samples only %s read), %.1f MiB %s\n",
                path.c_str(), range(rep.oldest_before, rep.oldest_after - 1).c_str(),
                dry_run ? "would be dropped" : "dropped",
                range(rep.oldest_after, store->version()).c_str(), u(rep.segments_removed),
                rep.segments_removed == 1 ? "" : "s", dry_run ? "to remove" : "removed",
                u(rep.samples_freed), one ? "it" : "they", rep.bytes_freed / 1048576.0,
                dry_run ? "would be freed; --dry-run changed nothing" : "freed");
  }
  return 0;
}

}  // namespace

void add_compact(CLI::App& app, int* rc) {
  auto* cmd = app.add_subcommand(
      "compact",
      "Drop versions older than the newest --keep and free the disk space only they used");
  auto store = std::make_shared<std::string>();
  auto keep = std::make_shared<uint64_t>(1);
  auto as_json = std::make_shared<bool>(false);
  auto dry_run = std::make_shared<bool>(false);
  cmd->add_option("STORE", *store, "Store folder")->required();
  cmd->add_option("--keep", *keep, "How many of the newest versions stay readable (at least 1)")
      ->check(CLI::Range(uint64_t{1}, uint64_t{1} << 40))
      ->capture_default_str();
  cmd->add_flag("--dry-run", *dry_run, "Say what would be dropped and freed, and change nothing");
  cmd->add_flag("--json", *as_json, "Print the result as JSON");
  cmd->callback([=] { *rc = run_compact(*store, *keep, *dry_run, *as_json); });
}

}  // namespace hv::cli
