// Store: manifest replay, crash-safe commits, tile reads. Format: docs/format/store.md.
#include "store/store.h"

#include <zlib.h>

#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <limits>
#include <nlohmann/json.hpp>

#include "store/src/coding.h"
#include "store/src/manifest_log.h"
#include "store/src/store_files.h"

namespace hv {
namespace {

using json = nlohmann::json;

json block_to_json(const BlockRef& b) {
  return json::array({b.segment, b.offset, b.size, b.count, b.key.x, b.key.y, b.key.z, b.key.t,
                      b.bounds.lo[0], b.bounds.lo[1], b.bounds.lo[2], b.bounds.lo[3],
                      b.bounds.hi[0], b.bounds.hi[1], b.bounds.hi[2], b.bounds.hi[3], b.selection_bits});
}

BlockRef block_from_json(const json& j) {
  BlockRef b;
  b.segment = j.at(0).get<uint64_t>();
  b.offset = j.at(1).get<uint64_t>();
  b.size = j.at(2).get<uint32_t>();
  b.count = j.at(3).get<uint32_t>();
  b.key = TileKey{j.at(4).get<int32_t>(), j.at(5).get<int32_t>(), j.at(6).get<int32_t>(),
                  j.at(7).get<int32_t>()};
  for (int i = 0; i < 4; ++i) {
    b.bounds.lo[i] = j.at(8 + i).get<float>();
    b.bounds.hi[i] = j.at(12 + i).get<float>();
  }
  b.selection_bits = j.size() > 16 ? j.at(16).get<uint32_t>() : ~uint32_t{0};  // unknown before format 3
  return b;
}

json objects_to_json(const std::vector<Eigen::Matrix4d>& v) {
  json a = json::array();
  for (const Eigen::Matrix4d& m : v) a.push_back(std::vector<double>(m.data(), m.data() + 16));  // column-major
  return a;
}

std::vector<Eigen::Matrix4d> objects_from_json(const json& a) {
  std::vector<Eigen::Matrix4d> v;
  for (const json& j : a) {
    const auto d = j.get<std::vector<double>>();
    if (d.size() != 16) throw json::other_error::create(501, "an object matrix has 16 numbers", nullptr);
    Eigen::Matrix4d m;
    for (int i = 0; i < 16; ++i) m.data()[i] = d[i];
    v.push_back(m);
  }
  return v;
}

json history_to_json(const std::vector<StoreVersion>& h) {
  json a = json::array();
  for (const StoreVersion& v : h) a.push_back(json::array({v.version, v.kind, v.note}));
  return a;
}

json selections_to_json(const std::map<std::string, SelectionInfo>& m) {
  json j = json::object();
  for (const auto& [name, info] : m) j[name] = json::array({info.bit, info.count});
  return j;
}

std::map<std::string, SelectionInfo> selections_from_json(const json& j) {
  std::map<std::string, SelectionInfo> m;
  for (auto it = j.begin(); it != j.end(); ++it) {
    m[it.key()] = SelectionInfo{it.value().at(0).get<int>(), it.value().at(1).get<uint64_t>()};
  }
  return m;
}

json keys_to_json(const std::set<TileKey>& keys) {
  json j = json::array();
  for (const TileKey& k : keys) j.push_back(json::array({k.x, k.y, k.z, k.t}));
  return j;
}

bool block_order(const BlockRef& a, const BlockRef& b) {
  return a.segment != b.segment ? a.segment < b.segment : a.offset < b.offset;
}

}  // namespace

Store::Store(Env* env, std::string path, OpenMode mode, size_t cache_bytes)
    : env_(env), path_(std::move(path)), mode_(mode),
      cache_(std::make_unique<TileCache>(cache_bytes)) {}

Store::~Store() {
  if (segment_) segment_->close();
  if (manifest_) manifest_->close();
}

std::string Store::segment_path(uint64_t id) const { return join_path(path_, segment_name(id)); }

std::string Store::manifest_path(uint64_t id) const { return join_path(path_, manifest_name(id)); }

bool Store::exists(Env* env, const std::string& path) {
  return env->file_exists(join_path(path, kCurrentFile));
}

Status Store::check_no_store_files(Env* env, const std::string& path) {
  // A folder without CURRENT is either new, or holds the debris of a creation that was
  // killed (a manifest of one header record, no segments), or is a store whose CURRENT
  // was lost: that one is damaged, and nothing in it may be overwritten or removed.
  std::vector<std::string> names;
  if (!env->list_dir(path, &names).is_ok()) return Status::ok();  // no folder yet
  std::vector<std::string> found;
  for (const std::string& n : names) {
    uint64_t id = 0;
    if (parse_numbered(n, "", ".hvseg", &id)) {
      found.push_back(n);
    } else if (parse_numbered(n, "MANIFEST-", "", &id)) {
      std::string data;
      ManifestScan scan;
      const bool debris = env->read_file(join_path(path, n), &data).is_ok() &&
                          scan_manifest(n, data, &scan).is_ok() && scan.records.size() <= 1;
      if (!debris) found.push_back(n);
    }
  }
  if (found.empty()) return Status::ok();
  std::sort(found.begin(), found.end());
  std::string list;
  for (size_t i = 0; i < found.size() && i < 3; ++i) list += (i ? ", " : "") + found[i];
  if (found.size() > 3) list += ", ... (" + std::to_string(found.size()) + " files)";
  return Status::corruption(join_path(path, kCurrentFile) +
                            ": damaged store: CURRENT is missing but the folder holds store files (" + list +
                            "); nothing was changed (hv check " + path + " reports what is there)");
}

Status Store::create(Env* env, const std::string& path, const StoreOptions& options,
                     size_t cache_bytes, std::unique_ptr<Store>* out) {
  if (exists(env, path)) {
    return Status::invalid_argument(path + ": a store already exists here");
  }
  if (!(options.grid.cell_size > 0) || options.grid.cell_frames <= 0 || !(options.grid.fps > 0)) {
    return Status::invalid_argument(path + ": grid cell size, cell frames and fps must be positive");
  }
  HV_RETURN_IF_ERROR(check_no_store_files(env, path));
  HV_RETURN_IF_ERROR(env->create_dirs(path));
  std::unique_ptr<Store> s(new Store(env, path, OpenMode::kWriter, cache_bytes));
  HV_RETURN_IF_ERROR(env->lock_file(join_path(path, kLockFile), &s->lock_));
  s->options_ = options;
  s->store_id_ = new_store_id();
  HV_RETURN_IF_ERROR(s->rewrite_manifest());
  // The debris of a killed creation (check_no_store_files allowed only that) goes.
  std::vector<std::string> names;
  HV_RETURN_IF_ERROR(env->list_dir(path, &names));
  for (const std::string& n : names) {
    uint64_t id = 0;
    if ((parse_numbered(n, "MANIFEST-", "", &id) && id != s->manifest_id_) || n == kCurrentTmpFile) {
      env->remove_file(join_path(path, n));
    }
  }
  *out = std::move(s);
  return Status::ok();
}

Status Store::open(Env* env, const std::string& path, OpenMode mode, size_t cache_bytes,
                   std::unique_ptr<Store>* out) {
  if (!exists(env, path)) {
    HV_RETURN_IF_ERROR(check_no_store_files(env, path));
    return Status::not_found(path + ": no store here (no CURRENT file)");
  }
  std::unique_ptr<Store> s(new Store(env, path, mode, cache_bytes));
  if (mode == OpenMode::kWriter) {
    HV_RETURN_IF_ERROR(env->lock_file(join_path(path, kLockFile), &s->lock_));
  }
  // Replay first: a damaged store is refused before any file is written or removed.
  HV_RETURN_IF_ERROR(s->load());
  if (mode == OpenMode::kWriter) {
    // After a torn tail (a crash mid-append) nothing is collected at this open.
    const bool clean = s->torn_bytes_ == 0;
    if (s->store_id_.empty()) s->store_id_ = new_store_id();  // a store from before store ids
    HV_RETURN_IF_ERROR(s->rewrite_manifest());
    if (clean) HV_RETURN_IF_ERROR(s->remove_unreferenced_files());
  }
  *out = std::move(s);
  return Status::ok();
}

Status Store::repair(Env* env, const std::string& path, RepairReport* report) {
  *report = RepairReport{};
  std::unique_ptr<Store> s(new Store(env, path, OpenMode::kWriter, 1 << 20));
  HV_RETURN_IF_ERROR(env->lock_file(join_path(path, kLockFile), &s->lock_));
  HV_RETURN_IF_ERROR(s->load(report));
  if (s->store_id_.empty()) s->store_id_ = new_store_id();
  HV_RETURN_IF_ERROR(s->rewrite_manifest());  // no garbage collection: nothing is removed
  report->manifest_written = s->manifest_file();
  return Status::ok();
}

Status Store::load(RepairReport* salvage) {
  const std::string cpath = join_path(path_, kCurrentFile);
  std::string current;
  uint64_t mid = 0;
  Status cs = env_->read_file(cpath, &current);
  if (cs.is_ok()) cs = decode_current(cpath, current, &mid);
  if (!cs.is_ok() && salvage) {
    // Without a usable CURRENT, the newest manifest in the folder is the best guess.
    std::vector<std::string> names;
    HV_RETURN_IF_ERROR(env_->list_dir(path_, &names));
    bool found = false;
    for (const std::string& n : names) {
      uint64_t id = 0;
      if (parse_numbered(n, "MANIFEST-", "", &id) && (!found || id > mid)) mid = id, found = true;
    }
    if (!found) return Status::corruption(path_ + ": cannot repair: no manifest in the folder");
    salvage->damage.push_back(cs.message() + "; repaired from " + manifest_name(mid) + ", the newest manifest");
  } else {
    HV_RETURN_IF_ERROR(cs);
  }
  manifest_id_ = mid;
  replayed_manifest_id_ = mid;
  const std::string mpath = manifest_path(mid);
  std::string data;
  Status rs = env_->read_file(mpath, &data);
  if (rs.is_not_found()) {
    return Status::corruption(cpath + ": damaged store: it names " + manifest_name(mid) + ", which is missing");
  }
  HV_RETURN_IF_ERROR(rs.with_context("reading manifest"));
  ManifestScan scan;
  if (salvage) {
    salvage_manifest(data, &scan);
    for (const auto& [lo, hi] : scan.damage) {
      salvage->damage.push_back(mpath + ": bytes " + std::to_string(lo) + ".." + std::to_string(hi) +
                                " are damaged and were skipped");
    }
  } else {
    HV_RETURN_IF_ERROR(scan_manifest(mpath, data, &scan));
  }
  torn_offset_ = scan.torn_offset;
  torn_bytes_ = scan.torn_bytes;

  struct OpenTxn {
    PendingTxn info;
    std::vector<BlockRef> blocks;
    std::set<TileKey> replaced;
    bool has_selections = false;
    std::map<std::string, SelectionInfo> selections;
    uint64_t next_id = 0;  // 0: the transaction made no ids
    bool has_history = false;
    std::vector<StoreVersion> history;
    bool has_rig = false;
    std::string rig;
    std::vector<Eigen::Matrix4d> objects;  // empty: unchanged
    bool tainted = false;  // salvage: damage fell inside it, so it is not intact
  };
  std::map<uint64_t, OpenTxn> open;
  bool have_header = false;
  auto drop = [&](const OpenTxn& t, const std::string& why) {
    salvage->dropped.push_back("transaction " + std::to_string(t.info.id) + " ('" + t.info.kind + "', " +
                               std::to_string(t.blocks.size()) + " blocks, " +
                               std::to_string(t.info.frames_done.size()) + " frames): " + why);
  };
  for (const ManifestRecord& r : scan.records) {
    if (r.after_damage) {
      for (auto& [id, t] : open) t.tainted = true;
    }
    auto damaged = [&](const std::string& what) {
      return Status::corruption(mpath + ": damaged at offset " + std::to_string(r.offset) + ": " + what);
    };
    json rec = json::parse(r.payload.begin(), r.payload.end(), nullptr, false);
    Status st = [&]() -> Status {
      if (rec.is_discarded() || !rec.is_object()) return damaged("the record is not a JSON object");
      try {
        const std::string type = rec.at("type").get<std::string>();
        if (type != "header" && !have_header) return damaged("the first record is not the header");
        if (type == "header") {
          if (have_header) return damaged("a second header record");
          const int fmt = rec.at("format").get<int>();
          if (fmt < kOldestStoreFormatVersion || fmt > kStoreFormatVersion) {
            return Status::invalid_argument(mpath + ": store format " + std::to_string(fmt) +
                                            " is not supported (this hv reads formats " +
                                            std::to_string(kOldestStoreFormatVersion) + " to " +
                                            std::to_string(kStoreFormatVersion) + ")");
          }
          format_read_ = fmt;
          const json& g = rec.at("grid");
          options_.grid.cell_size = g.at("cell_size").get<double>();
          options_.grid.cell_frames = g.at("cell_frames").get<int32_t>();
          options_.grid.fps = g.at("fps").get<double>();
          options_.units_per_metre = rec.at("units_per_metre").get<double>();
          if (!parse_codec(rec.at("codec").get<std::string>(), &options_.codec)) return damaged("unknown codec");
          options_.zstd_level = rec.at("zstd_level").get<int>();
          if (!(options_.grid.cell_size > 0) || options_.grid.cell_frames <= 0 || !(options_.grid.fps > 0)) {
            return damaged("the grid is not positive");
          }
          next_segment_ = std::max(next_segment_, rec.value("next_segment", uint64_t{1}));
          store_id_ = rec.value("store_id", std::string());
          have_header = true;
        } else if (type == "txn_begin") {
          const uint64_t id = rec.at("txn").get<uint64_t>();
          if (open.count(id)) return damaged("txn " + std::to_string(id) + " begins twice");
          OpenTxn& t = open[id];
          t.info.id = id;
          t.info.kind = rec.at("kind").get<std::string>();
          t.info.meta = rec.at("meta").get<std::string>();
          next_txn_ = std::max(next_txn_, id + 1);
        } else if (type == "checkpoint") {
          auto it = open.find(rec.at("txn").get<uint64_t>());
          if (it == open.end()) return damaged("checkpoint of a transaction that never began");
          for (const json& b : rec.at("blocks")) {
            it->second.blocks.push_back(block_from_json(b));
            next_segment_ = std::max(next_segment_, it->second.blocks.back().segment + 1);
          }
          for (const json& f : rec.at("frames")) it->second.info.frames_done.insert(f.get<int32_t>());
          it->second.info.progress = rec.at("progress").get<std::string>();
          if (rec.contains("replaced")) {
            for (const json& k : rec.at("replaced")) {
              it->second.replaced.insert(TileKey{k.at(0).get<int32_t>(), k.at(1).get<int32_t>(),
                                                 k.at(2).get<int32_t>(), k.at(3).get<int32_t>()});
            }
          }
          if (rec.contains("next_id")) it->second.next_id = rec.at("next_id").get<uint64_t>();
          if (rec.contains("objects")) it->second.objects = objects_from_json(rec.at("objects"));
          if (rec.contains("rig")) {
            it->second.has_rig = true;
            it->second.rig = rec.at("rig").get<std::string>();
          }
          if (rec.contains("history")) {  // a snapshot carries the versions before it
            it->second.has_history = true;
            for (const json& h : rec.at("history")) {
              it->second.history.push_back(StoreVersion{h.at(0).get<uint64_t>(), h.at(1).get<std::string>(),
                                                        h.at(2).get<std::string>()});
            }
          }
          if (rec.contains("selections")) {
            it->second.has_selections = true;
            it->second.selections = selections_from_json(rec.at("selections"));
          }
        } else if (type == "txn_commit") {
          auto it = open.find(rec.at("txn").get<uint64_t>());
          if (it == open.end()) return damaged("commit of a transaction that never began");
          if (it->second.tainted) {
            drop(it->second, "committed, but damage fell inside it");
            open.erase(it);
            return Status::ok();
          }
          for (const TileKey& k : it->second.replaced) tiles_.erase(k);
          if (it->second.has_selections) selections_ = it->second.selections;
          next_id_ = std::max(next_id_, it->second.next_id);
          if (it->second.has_rig) HV_RETURN_IF_ERROR(cameras_from_json(it->second.rig, mpath, &rig_));
          if (!it->second.objects.empty()) objects_ = it->second.objects;
          if (it->second.has_history) {
            history_ = it->second.history;
          } else {
            history_.push_back(StoreVersion{history_.empty() ? 1 : history_.back().version + 1, it->second.info.kind,
                                            rec.value("note", std::string())});
          }
          for (const BlockRef& b : it->second.blocks) {
            TileMeta& m = tiles_[b.key];
            m.blocks.push_back(b);
            m.count += b.count;
            m.bytes += b.size;
            m.bounds.extend(b.bounds);
            m.selection_bits |= b.selection_bits;
          }
          frames_.insert(it->second.info.frames_done.begin(), it->second.info.frames_done.end());
          open.erase(it);
        } else if (type == "txn_abort") {
          if (!open.erase(rec.at("txn").get<uint64_t>())) return damaged("abort of a transaction that never began");
        } else {
          return damaged("unknown record type '" + type + "'");
        }
      } catch (const json::exception& e) {
        return damaged(std::string("malformed record: ") + e.what());
      }
      return Status::ok();
    }();
    if (!st.is_ok()) {
      if (!salvage) return st;
      salvage->damage.push_back(st.message() + "; the record was skipped");
      if (rec.is_object() && rec.contains("txn") && rec["txn"].is_number_unsigned()) {
        auto it = open.find(rec["txn"].get<uint64_t>());
        if (it != open.end()) it->second.tainted = true;
      }
    }
  }
  if (!have_header) return Status::corruption(mpath + ": damaged: no header record");
  if (salvage) {
    if (!scan.damage.empty() && scan.damage.back().second == data.size()) {
      for (auto& [id, t] : open) t.tainted = true;  // damage after the last intact record
    }
    for (auto it = open.begin(); it != open.end();) {
      if (it->second.tainted) {
        drop(it->second, "unfinished, and damage fell inside it");
        it = open.erase(it);
      } else {
        ++it;
      }
    }
    while (open.size() > 1) {  // keep the newest unfinished transaction
      drop(open.begin()->second, "unfinished, and a later one began");
      open.erase(open.begin());
    }
  }
  if (open.size() > 1) return Status::corruption(mpath + ": damaged: more than one unfinished transaction");
  for (auto& [key, meta] : tiles_) std::sort(meta.blocks.begin(), meta.blocks.end(), block_order);
  index_tiles();
  if (!open.empty()) {
    OpenTxn& t = open.begin()->second;
    pending_ = std::make_unique<PendingTxn>(t.info);
    pending_->blocks = t.blocks.size();
    pending_blocks_ = std::move(t.blocks);
    for (const BlockRef& b : pending_blocks_) pending_segments_.insert(b.segment);
    replaced_ = t.replaced;
    pending_has_selections_ = t.has_selections;
    pending_selections_ = t.selections;
    pending_next_id_ = std::max(next_id_, t.next_id);
    pending_objects_ = t.objects.empty() ? objects_ : t.objects;
    if (t.has_rig) {
      pending_has_rig_ = true;
      HV_RETURN_IF_ERROR(cameras_from_json(t.rig, mpath, &pending_rig_));
    }
  }
  return Status::ok();
}

Status Store::rewrite_manifest() {
  // Files left by a killed writer may carry higher numbers than any manifest names.
  std::vector<std::string> names;
  HV_RETURN_IF_ERROR(env_->list_dir(path_, &names));
  for (const std::string& n : names) {
    uint64_t id = 0;
    if (parse_numbered(n, "", ".hvseg", &id)) next_segment_ = std::max(next_segment_, id + 1);
    if (parse_numbered(n, "MANIFEST-", "", &id)) manifest_id_ = std::max(manifest_id_, id);
  }
  const uint64_t new_id = manifest_id_ + 1;
  std::string data;
  json header = {{"type", "header"},
                 {"format", kStoreFormatVersion},
                 {"store_id", store_id_},
                 {"grid",
                  {{"cell_size", options_.grid.cell_size},
                   {"cell_frames", options_.grid.cell_frames},
                   {"fps", options_.grid.fps}}},
                 {"units_per_metre", options_.units_per_metre},
                 {"codec", codec_name(options_.codec)},
                 {"zstd_level", options_.zstd_level},
                 {"next_segment", next_segment_}};
  data += frame_manifest_record(header.dump());
  if (!tiles_.empty() || !frames_.empty() || !selections_.empty() || next_id_ > 1 || !history_.empty()) {
    std::vector<BlockRef> all;
    for (const auto& [key, meta] : tiles_) all.insert(all.end(), meta.blocks.begin(), meta.blocks.end());
    std::sort(all.begin(), all.end(), block_order);
    json blocks = json::array();
    for (const BlockRef& b : all) blocks.push_back(block_to_json(b));
    data += frame_manifest_record(json{{"type", "txn_begin"}, {"txn", 0}, {"kind", "snapshot"}, {"meta", ""}}.dump());
    data += frame_manifest_record(json{{"type", "checkpoint"}, {"txn", 0}, {"blocks", blocks},
                              {"frames", frames_}, {"progress", ""},
                              {"selections", selections_to_json(selections_)}, {"next_id", next_id_},
                              {"history", history_to_json(history_)}, {"rig", cameras_to_json(rig_)},
                              {"objects", objects_to_json(objects_)}}.dump());
    data += frame_manifest_record(json{{"type", "txn_commit"}, {"txn", 0}}.dump());
  }
  if (pending_) {
    json blocks = json::array();
    for (const BlockRef& b : pending_blocks_) blocks.push_back(block_to_json(b));
    data += frame_manifest_record(json{{"type", "txn_begin"}, {"txn", pending_->id}, {"kind", pending_->kind},
                              {"meta", pending_->meta}}.dump());
    json cp = {{"type", "checkpoint"}, {"txn", pending_->id}, {"blocks", blocks},
               {"frames", pending_->frames_done}, {"progress", pending_->progress},
               {"replaced", keys_to_json(replaced_)}};
    if (pending_has_selections_) cp["selections"] = selections_to_json(pending_selections_);
    if (pending_next_id_ > next_id_) cp["next_id"] = pending_next_id_;
    if (pending_has_rig_) cp["rig"] = cameras_to_json(pending_rig_);
    if (pending_objects_.size() > objects_.size()) cp["objects"] = objects_to_json(pending_objects_);
    data += frame_manifest_record(cp.dump());
  }
  const std::string mpath = manifest_path(new_id);
  std::unique_ptr<WritableFile> f;
  HV_RETURN_IF_ERROR(env_->new_writable_file(mpath, false, &f));
  Status s = f->append(data);
  if (s.is_ok()) s = f->sync();
  if (s.is_ok()) s = env_->sync_dir(path_);  // the new manifest exists before CURRENT names it
  if (s.is_ok()) s = write_file_atomic(env_, join_path(path_, kCurrentFile), encode_current(new_id));
  if (!s.is_ok()) {
    f->close();
    env_->remove_file(mpath);
    return s.with_context(path_ + ": writing manifest");
  }
  manifest_ = std::move(f);
  manifest_id_ = new_id;
  format_read_ = kStoreFormatVersion;
  return Status::ok();
}

Status Store::unreferenced_segments(std::set<uint64_t>* out) const {
  std::set<uint64_t> live = pending_segments_;
  for (const auto& [k, m] : tiles_) {
    for (const BlockRef& b : m.blocks) live.insert(b.segment);
  }
  std::vector<std::string> names;
  HV_RETURN_IF_ERROR(env_->list_dir(path_, &names));
  for (const std::string& n : names) {
    uint64_t id = 0;
    if (parse_numbered(n, "", ".hvseg", &id) && !live.count(id)) out->insert(id);
  }
  return Status::ok();
}

bool Store::manifest_of_this_store(const std::string& file) const {
  // The first record is the header; it names the store it belongs to.
  if (store_id_.empty()) return false;
  std::unique_ptr<RandomAccessFile> f;
  uint64_t size = 0;
  std::string head;
  if (!env_->file_size(file, &size).is_ok() || !env_->new_random_access_file(file, &f).is_ok()) return false;
  if (size < 8 || !f->read(0, 8, &head).is_ok()) return false;
  const uint64_t len = decode_fixed32(head.data());
  if (len > size - 8 || len > (1u << 24) || !f->read(0, 8 + len, &head).is_ok()) return false;
  ManifestScan scan;
  if (!scan_manifest(file, head, &scan).is_ok() || scan.records.size() != 1) return false;
  json h = json::parse(scan.records[0].payload.begin(), scan.records[0].payload.end(), nullptr, false);
  return h.is_object() && h.value("type", "") == "header" && h.value("store_id", "") == store_id_;
}

bool Store::is_debris_segment(uint64_t id) const {
  // Ours, and never sealed: a writer was killed while filling it, before any checkpoint
  // could name its blocks. A sealed segment no version names is not collected: its
  // checkpoint may be what a damaged or truncated manifest lost (hv check lists it).
  SegmentEnds ends;
  return !store_id_.empty() && read_segment_ends(env_, segment_path(id), &ends).is_ok() &&
         ends.store_id == store_id_ && !ends.sealed;
}

Status Store::remove_unreferenced_files() {
  // Runs only after a clean replay (Store::open), and removes only what this store wrote
  // (its name pattern and its store id inside) and no version names: unsealed segments
  // of a killed writer, superseded manifests, CURRENT's temp file.
  std::set<uint64_t> unref;
  HV_RETURN_IF_ERROR(unreferenced_segments(&unref));
  for (uint64_t id : unref) {
    if (is_debris_segment(id)) env_->remove_file(segment_path(id));
  }
  std::vector<std::string> names;
  HV_RETURN_IF_ERROR(env_->list_dir(path_, &names));
  for (const std::string& n : names) {
    uint64_t id = 0;
    const std::string file = join_path(path_, n);
    // The manifest this open replayed cleanly and then superseded is ours whatever its
    // header says (a format 1 store's has no store id).
    if (parse_numbered(n, "MANIFEST-", "", &id) && id != manifest_id_ &&
        (id == replayed_manifest_id_ || manifest_of_this_store(file))) {
      env_->remove_file(file);
    } else if (n == kCurrentTmpFile) {
      env_->remove_file(file);
    }
  }
  return Status::ok();
}

Status Store::append_record(const std::string& payload) {
  if (!sticky_error_.is_ok()) return sticky_error_;
  Status s = manifest_->append(frame_manifest_record(payload));
  if (s.is_ok()) s = manifest_->sync();
  if (!s.is_ok()) sticky_error_ = s.with_context(path_ + ": manifest write failed; reopen the store");
  return s.is_ok() ? s : sticky_error_;
}

Status Store::begin_txn(const std::string& kind, const std::string& meta) {
  if (mode_ != OpenMode::kWriter) return Status::invalid_argument(path_ + ": opened read-only");
  if (pending_) {
    return Status::busy(path_ + ": an unfinished '" + pending_->kind + "' transaction is pending");
  }
  auto t = std::make_unique<PendingTxn>();
  t->id = next_txn_;
  t->kind = kind;
  t->meta = meta;
  HV_RETURN_IF_ERROR(append_record(
      json{{"type", "txn_begin"}, {"txn", t->id}, {"kind", kind}, {"meta", meta}}.dump()));
  ++next_txn_;
  pending_next_id_ = next_id_;
  pending_objects_ = objects_;
  pending_ = std::move(t);
  return Status::ok();
}

Status Store::append_block(const EncodedBlock& block) {
  if (!pending_) return Status::invalid_argument(path_ + ": append_block outside a transaction");
  if (!sticky_error_.is_ok()) return sticky_error_;
  Status s;
  if (!segment_) {
    segment_id_ = next_segment_++;
    s = env_->new_writable_file(segment_path(segment_id_), false, &segment_);
    const std::string head = segment_header(store_id_);
    if (s.is_ok()) s = segment_->append(head);
    segment_size_ = head.size();
    pending_segments_.insert(segment_id_);
  }
  if (s.is_ok()) s = segment_->append(block.bytes);
  if (!s.is_ok()) {
    sticky_error_ = s;
    return s;
  }
  BlockRef ref;
  ref.key = block.key;
  ref.segment = segment_id_;
  ref.offset = segment_size_;
  ref.size = static_cast<uint32_t>(block.bytes.size());
  ref.count = block.count;
  ref.bounds = block.bounds;
  ref.selection_bits = block.selection_bits;
  unsynced_blocks_.push_back(ref);
  segment_size_ += block.bytes.size();
  return Status::ok();
}

Status Store::close_segment() {
  if (!segment_) return Status::ok();
  Status s = segment_->append(segment_seal(segment_size_));
  if (s.is_ok()) s = segment_->sync();
  Status c = segment_->close();
  if (s.is_ok()) s = c;
  if (s.is_ok()) s = env_->sync_dir(path_);
  segment_.reset();
  if (!s.is_ok()) sticky_error_ = s.with_context(path_ + ": segment write failed");
  return s.is_ok() ? s : sticky_error_;
}

Status Store::checkpoint(const std::vector<int32_t>& frames, const std::string& progress) {
  if (!pending_) return Status::invalid_argument(path_ + ": checkpoint outside a transaction");
  if (!sticky_error_.is_ok()) return sticky_error_;
  // Order matters: blocks durable first, then the record naming them (LevelDB LogAndApply).
  HV_RETURN_IF_ERROR(close_segment());
  json blocks = json::array();
  for (const BlockRef& b : unsynced_blocks_) blocks.push_back(block_to_json(b));
  json cp = {{"type", "checkpoint"}, {"txn", pending_->id}, {"blocks", blocks}, {"frames", frames},
             {"progress", progress}};
  if (!unsynced_replaced_.empty()) cp["replaced"] = keys_to_json(unsynced_replaced_);
  if (pending_has_selections_) cp["selections"] = selections_to_json(pending_selections_);
  if (pending_next_id_ > next_id_) cp["next_id"] = pending_next_id_;
  if (pending_has_rig_) cp["rig"] = cameras_to_json(pending_rig_);
  if (unsynced_objects_) cp["objects"] = objects_to_json(pending_objects_);
  HV_RETURN_IF_ERROR(append_record(cp.dump()));
  unsynced_rig_ = false;
  unsynced_objects_ = false;
  unsynced_selections_ = false;
  unsynced_ids_ = false;
  replaced_.insert(unsynced_replaced_.begin(), unsynced_replaced_.end());
  unsynced_replaced_.clear();
  pending_blocks_.insert(pending_blocks_.end(), unsynced_blocks_.begin(), unsynced_blocks_.end());
  pending_->blocks += unsynced_blocks_.size();
  unsynced_blocks_.clear();
  pending_->frames_done.insert(frames.begin(), frames.end());
  pending_->progress = progress;
  return Status::ok();
}

Status Store::commit_txn() {
  if (!pending_) return Status::invalid_argument(path_ + ": commit outside a transaction");
  if (segment_ || !unsynced_blocks_.empty() || !unsynced_replaced_.empty() || unsynced_selections_ ||
      unsynced_ids_ || unsynced_rig_ || unsynced_objects_) {
    HV_RETURN_IF_ERROR(checkpoint({}, pending_->progress));
  }
  json commit = {{"type", "txn_commit"}, {"txn", pending_->id}};
  if (!commit_note_.empty()) commit["note"] = commit_note_;
  HV_RETURN_IF_ERROR(append_record(commit.dump()));
  history_.push_back(StoreVersion{version() + 1, pending_->kind, commit_note_});
  std::set<uint64_t> maybe_dead;  // segments of the tiles this commit rewrote
  for (const TileKey& k : replaced_) {
    if (const TileMeta* m = tile_meta(k)) {
      for (const BlockRef& b : m->blocks) maybe_dead.insert(b.segment);
    }
    tiles_.erase(k);
    cache_->erase(k);
  }
  if (pending_has_selections_) selections_ = pending_selections_;
  next_id_ = pending_next_id_;
  if (pending_has_rig_) rig_ = pending_rig_;
  objects_ = pending_objects_;
  for (const BlockRef& b : pending_blocks_) {
    TileMeta& m = tiles_[b.key];
    m.blocks.push_back(b);
    std::sort(m.blocks.begin(), m.blocks.end(), block_order);
    m.count += b.count;
    m.bytes += b.size;
    m.bounds.extend(b.bounds);
    m.selection_bits |= b.selection_bits;
    cache_->erase(b.key);
  }
  frames_.insert(pending_->frames_done.begin(), pending_->frames_done.end());
  index_tiles();
  // The commit is durable: a segment whose every block it replaced is dead, and goes now
  // (the log says so; an open never has to guess which sealed segments are dead).
  for (const auto& [k, m] : tiles_) {
    for (const BlockRef& b : m.blocks) maybe_dead.erase(b.segment);
  }
  for (uint64_t id : maybe_dead) {
    {
      std::lock_guard<std::mutex> l(files_mu_);
      open_segments_.erase(id);
    }
    env_->remove_file(segment_path(id));
  }
  pending_.reset();
  pending_blocks_.clear();
  pending_segments_.clear();
  replaced_.clear();
  pending_has_selections_ = false;
  unsynced_selections_ = false;
  pending_selections_.clear();
  unsynced_ids_ = false;
  pending_next_id_ = next_id_;
  pending_has_rig_ = false;
  unsynced_rig_ = false;
  pending_rig_.clear();
  pending_objects_.clear();
  unsynced_objects_ = false;
  return Status::ok();
}

Status Store::replace_tile(const TileKey& key) {
  if (!pending_) return Status::invalid_argument(path_ + ": replace_tile outside a transaction");
  if (!replaced_.count(key)) unsynced_replaced_.insert(key);
  return Status::ok();
}

Status Store::add_object(const Eigen::Matrix4d& to_capture, uint32_t* id) {
  if (!pending_) return Status::invalid_argument(path_ + ": add_object outside a transaction");
  *id = static_cast<uint32_t>(pending_objects_.size());
  pending_objects_.push_back(to_capture);
  unsynced_objects_ = true;
  return Status::ok();
}

Status Store::set_rig(const std::vector<Camera>& cameras) {
  if (!pending_) return Status::invalid_argument(path_ + ": set_rig outside a transaction");
  pending_has_rig_ = true;
  unsynced_rig_ = true;
  pending_rig_ = cameras;
  return Status::ok();
}

void Store::set_commit_note(const std::string& note) { commit_note_ = note; }

Status Store::allocate_ids(uint64_t n, uint64_t* first) {
  if (!pending_) return Status::invalid_argument(path_ + ": allocate_ids outside a transaction");
  if (n > (kIdMadeByEdit - 1) - pending_next_id_) return Status::invalid_argument(path_ + ": sample ids exhausted");
  *first = kIdMadeByEdit | pending_next_id_;
  pending_next_id_ += n;
  unsynced_ids_ = unsynced_ids_ || n > 0;
  return Status::ok();
}

Status Store::set_selections(const std::map<std::string, SelectionInfo>& selections) {
  if (!pending_) return Status::invalid_argument(path_ + ": set_selections outside a transaction");
  pending_has_selections_ = true;
  unsynced_selections_ = true;
  pending_selections_ = selections;
  return Status::ok();
}

Status Store::abort_txn() {
  if (!pending_) return Status::ok();
  if (segment_) {
    segment_->close();
    segment_.reset();
  }
  HV_RETURN_IF_ERROR(append_record(json{{"type", "txn_abort"}, {"txn", pending_->id}}.dump()));
  for (uint64_t id : pending_segments_) env_->remove_file(segment_path(id));
  pending_.reset();
  pending_blocks_.clear();
  unsynced_blocks_.clear();
  pending_segments_.clear();
  replaced_.clear();
  unsynced_replaced_.clear();
  pending_has_selections_ = false;
  unsynced_selections_ = false;
  pending_selections_.clear();
  unsynced_ids_ = false;
  pending_next_id_ = next_id_;
  pending_has_rig_ = false;
  unsynced_rig_ = false;
  pending_rig_.clear();
  return Status::ok();
}

void Store::index_tiles() {
  sorted_keys_.clear();
  sorted_keys_.reserve(tiles_.size());
  for (const auto& [k, m] : tiles_) sorted_keys_.push_back(k);
  std::sort(sorted_keys_.begin(), sorted_keys_.end());
}

std::vector<TileKey> Store::tile_keys_in_cells(int32_t t_lo, int32_t t_hi) const {
  if (t_hi < t_lo) return {};
  constexpr int32_t kMin = std::numeric_limits<int32_t>::min();
  // Keys sort by t first, so a time-cell range is one contiguous run.
  const auto lo = std::lower_bound(sorted_keys_.begin(), sorted_keys_.end(), TileKey{kMin, kMin, kMin, t_lo});
  const auto hi = t_hi == std::numeric_limits<int32_t>::max()
                      ? sorted_keys_.end()
                      : std::lower_bound(lo, sorted_keys_.end(), TileKey{kMin, kMin, kMin, t_hi + 1});
  return std::vector<TileKey>(lo, hi);
}

std::vector<TileKey> Store::tile_keys_in_time(double t0, double t1) const {
  const Grid& g = options_.grid;
  return tile_keys_in_cells(g.cell_of_frame(g.frame_of_time(t0)), g.cell_of_frame(g.frame_of_time(t1)));
}

const TileMeta* Store::tile_meta(const TileKey& key) const {
  auto it = tiles_.find(key);
  return it == tiles_.end() ? nullptr : &it->second;
}

Status Store::open_segment_for_read(uint64_t id, const RandomAccessFile** out) const {
  std::lock_guard<std::mutex> l(files_mu_);
  auto it = open_segments_.find(id);
  if (it == open_segments_.end()) {
    std::unique_ptr<RandomAccessFile> f;
    HV_RETURN_IF_ERROR(env_->new_random_access_file(segment_path(id), &f));
    it = open_segments_.emplace(id, std::move(f)).first;
  }
  *out = it->second.get();
  return Status::ok();
}

Status Store::read_block(const BlockRef& b, std::vector<Hypersurfel>* out) const {
  const std::string where = segment_path(b.segment) + " @" + std::to_string(b.offset);
  const RandomAccessFile* f = nullptr;
  Status s = open_segment_for_read(b.segment, &f);
  if (s.is_not_found()) {
    return Status::corruption(where + ": damaged store: the segment the manifest names is missing");
  }
  HV_RETURN_IF_ERROR(s);
  uint64_t size = 0;
  HV_RETURN_IF_ERROR(env_->file_size(segment_path(b.segment), &size));
  if (b.offset + b.size > size) {
    return Status::corruption(where + ": damaged: the block needs bytes up to " + std::to_string(b.offset + b.size) +
                              " but the segment has " + std::to_string(size) + " (truncated)");
  }
  std::string bytes;
  HV_RETURN_IF_ERROR(f->read(b.offset, b.size, &bytes));
  const size_t before = out->size();
  HV_RETURN_IF_ERROR(decode_tile_block(bytes, options_.grid, b.key, where, out));
  if (out->size() - before != b.count) {
    return Status::corruption(where + ": damaged: the block holds " + std::to_string(out->size() - before) +
                              " samples, the manifest says " + std::to_string(b.count));
  }
  return Status::ok();
}

Status Store::read_tile(const TileKey& key, TileCache::Handle* out) const {
  *out = cache_->lookup(key);
  if (*out) return Status::ok();
  const TileMeta* meta = tile_meta(key);
  if (!meta) return Status::not_found(path_ + ": no tile " + key.to_string());
  auto tile = std::make_shared<Tile>();
  tile->key = key;
  tile->surfels.reserve(meta->count);
  for (const BlockRef& b : meta->blocks) HV_RETURN_IF_ERROR(read_block(b, &tile->surfels));
  *out = cache_->insert(std::move(tile));
  return Status::ok();
}

StoreSummary Store::summary() const {
  StoreSummary s;
  s.options = options_;
  s.frames = frames_;
  std::set<uint64_t> segs;
  for (const auto& [k, m] : tiles_) {
    ++s.tiles;
    s.blocks += m.blocks.size();
    s.hypersurfels += m.count;
    s.bounds.extend(m.bounds);
    for (const BlockRef& b : m.blocks) segs.insert(b.segment);
  }
  s.segments = segs.size();
  for (uint64_t id : segs) {
    uint64_t size = 0;
    if (env_->file_size(segment_path(id), &size).is_ok()) s.bytes_on_disk += size;
  }
  uint64_t msize = 0;
  if (env_->file_size(manifest_path(manifest_id_), &msize).is_ok()) s.bytes_on_disk += msize;
  if (pending_) {
    s.has_pending = true;
    s.pending = *pending_;
  }
  s.selections = selections_;
  s.version = version();
  for (const Camera& c : rig_) s.cameras.push_back(c.name);
  s.store_id = store_id_;
  s.format_version = format_read_;
  s.torn_tail_offset = torn_offset_;
  s.torn_tail_bytes = torn_bytes_;
  return s;
}

}  // namespace hv
