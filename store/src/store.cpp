// Store: manifest replay, crash-safe commits, tile reads. Format: docs/format/store.md.
#include "store/store.h"

#include <zlib.h>

#include <algorithm>
#include <limits>
#include <cinttypes>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "store/src/coding.h"

namespace hv {
namespace {

using json = nlohmann::json;

constexpr char kCurrent[] = "CURRENT";
constexpr char kLock[] = "LOCK";
constexpr char kSegmentMagic[] = "HVSEG001";  // 8 bytes at the start of every segment

bool parse_numbered(const std::string& name, const std::string& prefix,
                    const std::string& suffix, uint64_t* id) {
  if (name.size() <= prefix.size() + suffix.size()) return false;
  if (name.compare(0, prefix.size(), prefix) != 0) return false;
  if (name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) return false;
  const std::string digits = name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
  if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos) return false;
  *id = std::stoull(digits);
  return true;
}

json block_to_json(const BlockRef& b) {
  return json::array({b.segment, b.offset, b.size, b.count, b.key.x, b.key.y, b.key.z, b.key.t,
                      b.bounds.lo[0], b.bounds.lo[1], b.bounds.lo[2], b.bounds.lo[3],
                      b.bounds.hi[0], b.bounds.hi[1], b.bounds.hi[2], b.bounds.hi[3]});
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
  return b;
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

std::string frame_record(const std::string& payload) {
  std::string rec;
  put_fixed32(&rec, static_cast<uint32_t>(payload.size()));
  put_fixed32(&rec, static_cast<uint32_t>(crc32(0L, reinterpret_cast<const Bytef*>(payload.data()),
                                                static_cast<uInt>(payload.size()))));
  rec += payload;
  return rec;
}

}  // namespace

Store::Store(Env* env, std::string path, OpenMode mode, size_t cache_bytes)
    : env_(env), path_(std::move(path)), mode_(mode),
      cache_(std::make_unique<TileCache>(cache_bytes)) {}

Store::~Store() {
  if (segment_) segment_->close();
  if (manifest_) manifest_->close();
}

std::string Store::segment_path(uint64_t id) const {
  char name[32];
  std::snprintf(name, sizeof(name), "%06" PRIu64 ".hvseg", id);
  return join_path(path_, name);
}

std::string Store::manifest_path(uint64_t id) const {
  char name[32];
  std::snprintf(name, sizeof(name), "MANIFEST-%06" PRIu64, id);
  return join_path(path_, name);
}

bool Store::exists(Env* env, const std::string& path) {
  return env->file_exists(join_path(path, kCurrent));
}

Status Store::create(Env* env, const std::string& path, const StoreOptions& options,
                     size_t cache_bytes, std::unique_ptr<Store>* out) {
  if (exists(env, path)) {
    return Status::invalid_argument(path + ": a store already exists here");
  }
  if (!(options.grid.cell_size > 0) || options.grid.cell_frames <= 0 || !(options.grid.fps > 0)) {
    return Status::invalid_argument(path + ": grid cell size, cell frames and fps must be positive");
  }
  HV_RETURN_IF_ERROR(env->create_dirs(path));
  std::unique_ptr<Store> s(new Store(env, path, OpenMode::kWriter, cache_bytes));
  HV_RETURN_IF_ERROR(env->lock_file(join_path(path, kLock), &s->lock_));
  s->options_ = options;
  // A directory without CURRENT may hold debris of a creation that was killed.
  HV_RETURN_IF_ERROR(s->rewrite_manifest());
  HV_RETURN_IF_ERROR(s->remove_unreferenced_files());
  *out = std::move(s);
  return Status::ok();
}

Status Store::open(Env* env, const std::string& path, OpenMode mode, size_t cache_bytes,
                   std::unique_ptr<Store>* out) {
  if (!exists(env, path)) {
    return Status::not_found(path + ": no store here (no CURRENT file)");
  }
  std::unique_ptr<Store> s(new Store(env, path, mode, cache_bytes));
  if (mode == OpenMode::kWriter) {
    HV_RETURN_IF_ERROR(env->lock_file(join_path(path, kLock), &s->lock_));
  }
  HV_RETURN_IF_ERROR(s->load());
  if (mode == OpenMode::kWriter) {
    HV_RETURN_IF_ERROR(s->rewrite_manifest());
    HV_RETURN_IF_ERROR(s->remove_unreferenced_files());
  }
  *out = std::move(s);
  return Status::ok();
}

Status Store::load() {
  std::string current;
  HV_RETURN_IF_ERROR(env_->read_file(join_path(path_, kCurrent), &current));
  while (!current.empty() && (current.back() == '\n' || current.back() == '\r')) current.pop_back();
  uint64_t mid = 0;
  if (!parse_numbered(current, "MANIFEST-", "", &mid)) {
    return Status::corruption(join_path(path_, kCurrent) + ": does not name a manifest");
  }
  manifest_id_ = mid;
  const std::string mpath = manifest_path(mid);
  std::string data;
  HV_RETURN_IF_ERROR(env_->read_file(mpath, &data).with_context("reading manifest"));

  struct OpenTxn {
    PendingTxn info;
    std::vector<BlockRef> blocks;
    std::set<TileKey> replaced;
    bool has_selections = false;
    std::map<std::string, SelectionInfo> selections;
  };
  std::map<uint64_t, OpenTxn> open;
  bool have_header = false;
  size_t pos = 0;
  while (pos < data.size()) {
    if (data.size() - pos < 8) break;  // torn tail: the last append never completed
    const uint32_t len = decode_fixed32(data.data() + pos);
    const uint32_t crc = decode_fixed32(data.data() + pos + 4);
    if (len > data.size() - pos - 8) break;  // torn tail
    const char* payload = data.data() + pos + 8;
    const uint32_t actual =
        static_cast<uint32_t>(crc32(0L, reinterpret_cast<const Bytef*>(payload), len));
    const bool last = pos + 8 + len == data.size();
    if (actual != crc) {
      if (last) break;  // torn final record: its commit never happened
      return Status::corruption(mpath + ": checksum mismatch in record at offset " +
                                std::to_string(pos));
    }
    json rec = json::parse(payload, payload + len, nullptr, false);
    if (rec.is_discarded() || !rec.is_object()) {
      return Status::corruption(mpath + ": unreadable record at offset " + std::to_string(pos));
    }
    try {
      const std::string type = rec.at("type").get<std::string>();
      if (type == "header") {
        const int fmt = rec.at("format").get<int>();
        if (fmt != kStoreFormatVersion) {
          return Status::invalid_argument(mpath + ": store format " + std::to_string(fmt) +
                                          " is not supported (this hv reads format " +
                                          std::to_string(kStoreFormatVersion) + ")");
        }
        const json& g = rec.at("grid");
        options_.grid.cell_size = g.at("cell_size").get<double>();
        options_.grid.cell_frames = g.at("cell_frames").get<int32_t>();
        options_.grid.fps = g.at("fps").get<double>();
        options_.units_per_metre = rec.at("units_per_metre").get<double>();
        if (!parse_codec(rec.at("codec").get<std::string>(), &options_.codec)) {
          return Status::corruption(mpath + ": unknown codec");
        }
        options_.zstd_level = rec.at("zstd_level").get<int>();
        next_segment_ = std::max(next_segment_, rec.value("next_segment", uint64_t{1}));
        have_header = true;
      } else if (type == "txn_begin") {
        const uint64_t id = rec.at("txn").get<uint64_t>();
        OpenTxn& t = open[id];
        t.info.id = id;
        t.info.kind = rec.at("kind").get<std::string>();
        t.info.meta = rec.at("meta").get<std::string>();
        next_txn_ = std::max(next_txn_, id + 1);
      } else if (type == "checkpoint") {
        auto it = open.find(rec.at("txn").get<uint64_t>());
        if (it == open.end()) return Status::corruption(mpath + ": checkpoint of unknown txn");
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
        if (rec.contains("selections")) {
          it->second.has_selections = true;
          it->second.selections = selections_from_json(rec.at("selections"));
        }
      } else if (type == "txn_commit") {
        auto it = open.find(rec.at("txn").get<uint64_t>());
        if (it == open.end()) return Status::corruption(mpath + ": commit of unknown txn");
        for (const TileKey& k : it->second.replaced) tiles_.erase(k);
        if (it->second.has_selections) selections_ = it->second.selections;
        for (const BlockRef& b : it->second.blocks) {
          TileMeta& m = tiles_[b.key];
          m.blocks.push_back(b);
          m.count += b.count;
          m.bytes += b.size;
          m.bounds.extend(b.bounds);
        }
        frames_.insert(it->second.info.frames_done.begin(), it->second.info.frames_done.end());
        open.erase(it);
      } else if (type == "txn_abort") {
        open.erase(rec.at("txn").get<uint64_t>());
      } else {
        return Status::corruption(mpath + ": unknown record type '" + type + "'");
      }
    } catch (const json::exception& e) {
      return Status::corruption(mpath + ": malformed record at offset " + std::to_string(pos) +
                                ": " + e.what());
    }
    pos += 8 + len;
  }
  if (!have_header) return Status::corruption(mpath + ": no header record");
  if (open.size() > 1) return Status::corruption(mpath + ": more than one unfinished txn");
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
                 {"grid",
                  {{"cell_size", options_.grid.cell_size},
                   {"cell_frames", options_.grid.cell_frames},
                   {"fps", options_.grid.fps}}},
                 {"units_per_metre", options_.units_per_metre},
                 {"codec", codec_name(options_.codec)},
                 {"zstd_level", options_.zstd_level},
                 {"next_segment", next_segment_}};
  data += frame_record(header.dump());
  if (!tiles_.empty() || !frames_.empty() || !selections_.empty()) {
    std::vector<BlockRef> all;
    for (const auto& [key, meta] : tiles_) all.insert(all.end(), meta.blocks.begin(), meta.blocks.end());
    std::sort(all.begin(), all.end(), block_order);
    json blocks = json::array();
    for (const BlockRef& b : all) blocks.push_back(block_to_json(b));
    data += frame_record(json{{"type", "txn_begin"}, {"txn", 0}, {"kind", "snapshot"}, {"meta", ""}}.dump());
    data += frame_record(json{{"type", "checkpoint"}, {"txn", 0}, {"blocks", blocks},
                              {"frames", frames_}, {"progress", ""},
                              {"selections", selections_to_json(selections_)}}.dump());
    data += frame_record(json{{"type", "txn_commit"}, {"txn", 0}}.dump());
  }
  if (pending_) {
    json blocks = json::array();
    for (const BlockRef& b : pending_blocks_) blocks.push_back(block_to_json(b));
    data += frame_record(json{{"type", "txn_begin"}, {"txn", pending_->id}, {"kind", pending_->kind},
                              {"meta", pending_->meta}}.dump());
    json cp = {{"type", "checkpoint"}, {"txn", pending_->id}, {"blocks", blocks},
               {"frames", pending_->frames_done}, {"progress", pending_->progress},
               {"replaced", keys_to_json(replaced_)}};
    if (pending_has_selections_) cp["selections"] = selections_to_json(pending_selections_);
    data += frame_record(cp.dump());
  }
  const std::string mpath = manifest_path(new_id);
  std::unique_ptr<WritableFile> f;
  HV_RETURN_IF_ERROR(env_->new_writable_file(mpath, false, &f));
  Status s = f->append(data);
  if (s.is_ok()) s = f->sync();
  if (s.is_ok()) s = write_file_atomic(env_, join_path(path_, kCurrent),
                                          mpath.substr(mpath.find_last_of('/') + 1) + "\n");
  if (!s.is_ok()) {
    f->close();
    env_->remove_file(mpath);
    return s.with_context(path_ + ": writing manifest");
  }
  manifest_ = std::move(f);
  manifest_id_ = new_id;
  return Status::ok();
}

Status Store::remove_unreferenced_files() {
  // Live segments are those the visible tiles name (a segment whose every block a later
  // edit replaced is not) plus the pending transaction's.
  std::set<uint64_t> live = pending_segments_;
  for (const auto& [k, m] : tiles_) {
    for (const BlockRef& b : m.blocks) live.insert(b.segment);
  }
  std::vector<std::string> names;
  HV_RETURN_IF_ERROR(env_->list_dir(path_, &names));
  for (const std::string& n : names) {
    uint64_t id = 0;
    bool drop = false;
    if (parse_numbered(n, "", ".hvseg", &id)) {
      drop = !live.count(id);
    } else if (parse_numbered(n, "MANIFEST-", "", &id)) {
      drop = id != manifest_id_;
    } else if (n.size() > 4 && n.compare(n.size() - 4, 4, ".tmp") == 0) {
      drop = true;
    }
    if (drop) env_->remove_file(join_path(path_, n));
  }
  return Status::ok();
}

Status Store::append_record(const std::string& payload) {
  if (!sticky_error_.is_ok()) return sticky_error_;
  Status s = manifest_->append(frame_record(payload));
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
    if (s.is_ok()) s = segment_->append(std::string_view(kSegmentMagic, 8));
    segment_size_ = 8;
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
  unsynced_blocks_.push_back(ref);
  segment_size_ += block.bytes.size();
  return Status::ok();
}

Status Store::close_segment() {
  if (!segment_) return Status::ok();
  Status s = segment_->sync();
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
  HV_RETURN_IF_ERROR(append_record(cp.dump()));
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
  if (segment_ || !unsynced_blocks_.empty() || !unsynced_replaced_.empty() || pending_has_selections_) {
    HV_RETURN_IF_ERROR(checkpoint({}, pending_->progress));
  }
  HV_RETURN_IF_ERROR(append_record(json{{"type", "txn_commit"}, {"txn", pending_->id}}.dump()));
  for (const TileKey& k : replaced_) {
    tiles_.erase(k);
    cache_->erase(k);
  }
  if (pending_has_selections_) selections_ = pending_selections_;
  for (const BlockRef& b : pending_blocks_) {
    TileMeta& m = tiles_[b.key];
    m.blocks.push_back(b);
    std::sort(m.blocks.begin(), m.blocks.end(), block_order);
    m.count += b.count;
    m.bytes += b.size;
    m.bounds.extend(b.bounds);
    cache_->erase(b.key);
  }
  frames_.insert(pending_->frames_done.begin(), pending_->frames_done.end());
  index_tiles();
  pending_.reset();
  pending_blocks_.clear();
  pending_segments_.clear();
  replaced_.clear();
  pending_has_selections_ = false;
  pending_selections_.clear();
  return Status::ok();
}

Status Store::replace_tile(const TileKey& key) {
  if (!pending_) return Status::invalid_argument(path_ + ": replace_tile outside a transaction");
  if (!replaced_.count(key)) unsynced_replaced_.insert(key);
  return Status::ok();
}

Status Store::set_selections(const std::map<std::string, SelectionInfo>& selections) {
  if (!pending_) return Status::invalid_argument(path_ + ": set_selections outside a transaction");
  pending_has_selections_ = true;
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
  pending_selections_.clear();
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

Status Store::read_tile(const TileKey& key, TileCache::Handle* out) const {
  *out = cache_->lookup(key);
  if (*out) return Status::ok();
  const TileMeta* meta = tile_meta(key);
  if (!meta) return Status::not_found(path_ + ": no tile " + key.to_string());
  auto tile = std::make_shared<Tile>();
  tile->key = key;
  tile->surfels.reserve(meta->count);
  std::string bytes;
  for (const BlockRef& b : meta->blocks) {
    const RandomAccessFile* f = nullptr;
    HV_RETURN_IF_ERROR(open_segment_for_read(b.segment, &f));
    HV_RETURN_IF_ERROR(f->read(b.offset, b.size, &bytes));
    HV_RETURN_IF_ERROR(decode_tile_block(bytes, options_.grid, key,
                                         segment_path(b.segment) + " @" + std::to_string(b.offset),
                                         &tile->surfels));
  }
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
  return s;
}

}  // namespace hv
