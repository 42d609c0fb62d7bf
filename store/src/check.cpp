// hv check: verify every byte a store names (store/check.h).
#include "store/check.h"

#include <nlohmann/json.hpp>
#include <set>

#include "store/src/store_files.h"
#include "store/store.h"

namespace hv {

std::string CheckReport::to_json() const {
  nlohmann::json j = {{"ok", ok()},
                      {"problems", problems},
                      {"notes", notes},
                      {"versions_checked", versions_checked},
                      {"segments_checked", segments_checked},
                      {"blocks_checked", blocks_checked},
                      {"samples_checked", samples_checked},
                      {"bytes_checked", bytes_checked}};
  return j.dump(2);
}

Status check_store(Env* env, const std::string& path, CheckReport* report,
                   const std::function<void(uint64_t, uint64_t)>& progress) {
  *report = CheckReport{};
  std::unique_ptr<Store> store;
  // With every readable version's history: undo must work too, so each version's blocks
  // are checked, not only the latest's.
  Status s = Store::open_with_history(env, path, 1 << 20, &store);
  if (!s.is_ok()) {
    // No store at all is not a damaged one (hv info says the same).
    if (s.is_io_error() || s.is_not_found()) return s;
    report->problems.push_back(s.message());
    return Status::ok();
  }
  const StoreSummary sum = store->summary();
  if (sum.torn_tail_bytes) {
    report->notes.push_back(
        store->manifest_file() + ": " + std::to_string(sum.torn_tail_bytes) + " bytes at offset " +
        std::to_string(sum.torn_tail_offset) +
        " are an append a crash interrupted (ignored; the next writer drops them)");
  }
  // Every block of every readable version (each once), then the pending transaction's.
  std::vector<BlockRef> blocks;
  std::set<std::pair<uint64_t, uint64_t>> seen;
  const auto add = [&](const BlockRef& b) {
    if (seen.emplace(b.segment, b.offset).second) blocks.push_back(b);
  };
  const uint64_t oldest = store->oldest_readable_version();
  for (uint64_t n = oldest; n >= 1 && n <= store->version(); ++n) {
    Version v;
    const Status vs = store->version_at(n, &v);
    if (!vs.is_ok()) {
      report->problems.push_back(vs.message());
      continue;
    }
    for (size_t i = 0; i < v.tiles.size(); ++i) {
      for (const TileBlock& b : v.tiles.meta(i).blocks) add(b.ref(v.tiles.key(i)));
    }
    ++report->versions_checked;
  }
  for (const TileKey& k : store->tile_keys()) {  // the latest (also when it has no versions yet)
    for (const TileBlock& b : store->tile_meta(k)->blocks) add(b.ref(k));
  }
  for (const BlockRef& b : store->pending_blocks()) add(b);
  if (oldest > 1) {
    report->notes.push_back("versions 1 to " + std::to_string(oldest - 1) +
                            " were dropped by hv compact and are not checked (nothing reads them)");
  }

  std::set<uint64_t> referenced;
  for (const BlockRef& b : blocks) referenced.insert(b.segment);
  for (uint64_t id : referenced) {
    const std::string file = store->segment_path(id);
    SegmentEnds ends;
    Status hs = read_segment_ends(env, file, &ends);
    if (hs.is_not_found())
      hs = Status::corruption(file + ": damaged store: the segment the manifest names is missing");
    if (hs.is_ok() && !ends.store_id.empty() && ends.store_id != sum.store_id) {
      hs = Status::corruption(file + ": damaged at offset 8: the segment belongs to store " +
                              ends.store_id + ", not " + sum.store_id);
    }
    if (!hs.is_ok()) report->problems.push_back(hs.message());
    ++report->segments_checked;
  }
  std::vector<Hypersurfel> scratch;
  for (size_t i = 0; i < blocks.size(); ++i) {
    scratch.clear();
    Status bs = store->read_block(blocks[i], &scratch);
    if (!bs.is_ok()) {
      report->problems.push_back(bs.message());
    } else {
      report->samples_checked += scratch.size();
      report->bytes_checked += blocks[i].size;
    }
    ++report->blocks_checked;
    if (progress && (i % 256 == 0 || i + 1 == blocks.size())) progress(i + 1, blocks.size());
  }

  std::vector<std::string> names;
  HV_RETURN_IF_ERROR(env->list_dir(path, &names));
  for (const std::string& n : names) {
    uint64_t id = 0;
    if (!parse_numbered(n, "", ".hvseg", &id) || referenced.count(id)) continue;
    const std::string file = join_path(path, n);
    SegmentEnds ends;
    const bool sealed = read_segment_ends(env, file, &ends).is_ok() && ends.sealed;
    const uint64_t size = ends.size;
    report->notes.push_back(
        file + ": no version names this segment (" + std::to_string(size) + " bytes); " +
        (sealed ? "it was finished, so it is kept: a checkpoint the manifest no longer has "
                  "may name it"
                : "unfinished, left by a killed writer: the next writer removes it"));
  }
  return Status::ok();
}

}  // namespace hv
