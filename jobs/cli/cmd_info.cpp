// hv info: what a store holds.
#include <cstdio>
#include <nlohmann/json.hpp>

#include "jobs/cli/commands.h"

namespace hv::cli {

std::string summary_json(const StoreSummary& s) {
  nlohmann::json j;
  j["format_version"] = s.format_version;
  j["store_id"] = s.store_id;
  j["manifest_torn_tail_bytes"] = s.torn_tail_bytes;
  j["frames"] = s.frames.size();
  if (!s.frames.empty()) {
    j["first_frame"] = *s.frames.begin();
    j["last_frame"] = *s.frames.rbegin();
    j["time_range_s"] = {*s.frames.begin() / s.options.grid.fps,
                         *s.frames.rbegin() / s.options.grid.fps};
  }
  j["fps"] = s.options.grid.fps;
  if (!s.bounds.empty()) {
    j["bounds"] = {{"min", {s.bounds.lo[0], s.bounds.lo[1], s.bounds.lo[2], s.bounds.lo[3]}},
                   {"max", {s.bounds.hi[0], s.bounds.hi[1], s.bounds.hi[2], s.bounds.hi[3]}}};
  }
  j["grid"] = {{"cell_size", s.options.grid.cell_size},
               {"cell_frames", s.options.grid.cell_frames}};
  j["units_per_metre"] = s.options.units_per_metre;
  j["codec"] = codec_name(s.options.codec);
  // The largest position error the codec introduces (lossy: along the capturing camera's
  // axis; docs/format/store.md), millimetres.
  j["codec_position_error_mm"] =
      codec_position_error(s.options.grid, s.options.codec) / s.options.units_per_metre * 1e3;
  j["tiles"] = s.tiles;
  j["blocks"] = s.blocks;
  j["segments"] = s.segments;
  j["hypersurfels"] = s.hypersurfels;
  j["bytes_on_disk"] = s.bytes_on_disk;
  j["bytes_per_hypersurfel"] = s.bytes_per_hypersurfel();
  j["version"] = s.version;
  j["viewing"] = s.viewing;
  j["oldest_version"] = s.oldest_version;
  j["history_bytes"] = s.history_bytes;
  j["cameras"] = s.cameras;
  j["selections"] = nlohmann::json::object();
  for (const auto& [name, info] : s.selections)
    j["selections"][name] = {{"bit", info.bit}, {"count", info.count}};
  if (s.has_pending) {
    j["pending"] = {{"kind", s.pending.kind},
                    {"frames_checkpointed", s.pending.frames_done.size()},
                    {"blocks", s.pending.blocks}};
  } else {
    j["pending"] = nullptr;
  }
  return j.dump(2);
}

int print_info(const std::string& path, bool as_json, uint64_t version) {
  std::unique_ptr<Store> store;
  Status s = version ? Store::open_version(Env::posix(), path, version, 1 << 20, &store)
                     : Store::open(Env::posix(), path, OpenMode::kReadOnly, 1 << 20, &store);
  if (!s.is_ok()) return report_error("info", s);
  const StoreSummary sum = store->summary();
  if (as_json) {
    std::printf("%s\n", summary_json(sum).c_str());
  } else {
    std::printf("store:           %s (format %d)\n%s", path.c_str(), sum.format_version,
                sum.to_string().c_str());
  }
  return 0;
}

void add_info(CLI::App& app, int* rc) {
  auto* cmd =
      app.add_subcommand("info", "Summarise a store: frames, bounds, tiles, hypersurfels, bytes");
  auto path = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  auto version = std::make_shared<uint64_t>(0);
  cmd->add_option("STORE", *path, "Store folder")->required();
  cmd->add_flag("--json", *json, "Machine-readable output");
  cmd->add_option("--version", *version, "Summarise this earlier version (hv log lists them)")
      ->check(CLI::PositiveNumber);
  cmd->callback([=] { *rc = print_info(*path, *json, *version); });
}

}  // namespace hv::cli
