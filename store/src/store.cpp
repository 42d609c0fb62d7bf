// Store: manifest replay, crash-safe commits, tile reads. Format: docs/format/store.md.
#include "store/store.h"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <cinttypes>
#include <cstdio>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>

#include "store/base/log.h"
#include "store/src/block_list.h"
#include "store/src/coding.h"
#include "store/src/manifest_log.h"
#include "store/src/manifest_record.h"
#include "store/src/manifest_replay.h"
#include "store/src/store_files.h"

namespace hv {
namespace {

using json = nlohmann::json;
}  // namespace

Store::CommittedEdit Store::committed(uint64_t txn, uint64_t version, VersionEdit edit,
                                      std::vector<std::string> packed) {
  CommittedEdit c{txn, version, std::move(edit), std::move(packed), {}};
  uint64_t listed = 0;
  for (const std::string& p : c.packed) {
    uint64_t n = 0;
    listed = block_list_count(p, &n) ? listed + n : ~uint64_t{0};
  }
  if (listed != c.edit.blocks.size()) {  // lists that are not exactly these blocks: pack them anew
    c.packed.clear();
    if (!c.edit.blocks.empty()) c.packed.push_back(pack_block_list(c.edit.blocks));
  }
  for (const BlockRef& b : c.edit.blocks) c.segments.insert(b.segment);
  c.edit.blocks =
      std::vector<BlockRef>();  // held packed: 28 bytes a block on the synthetic store, not 80
  return c;
}

Status Store::unpacked(const CommittedEdit& c, VersionEdit* out) {
  *out = c.edit;
  for (const std::string& p : c.packed) HV_RETURN_IF_ERROR(unpack_block_list(p, &out->blocks));
  return Status::ok();
}

Store::Store(Env* env, std::string path, OpenMode mode, size_t cache_bytes)
    : env_(env),
      path_(std::move(path)),
      mode_(mode),
      cache_(std::make_unique<TileCache>(cache_bytes)) {}

Store::~Store() {
  if (segment_) segment_->close().ignore_error();
  if (manifest_) manifest_->close().ignore_error();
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
  return Status::corruption(
      join_path(path, kCurrentFile) +
      ": damaged store: CURRENT is missing but the folder holds store files (" + list +
      "); nothing was changed (hv check " + path + " reports what is there)");
}

Status Store::create(Env* env, const std::string& path, const StoreOptions& options,
                     size_t cache_bytes, std::unique_ptr<Store>* out) {
  if (exists(env, path)) {
    return Status::invalid_argument(path + ": a store already exists here");
  }
  if (!(options.grid.cell_size > 0) || options.grid.cell_frames <= 0 || !(options.grid.fps > 0)) {
    return Status::invalid_argument(path +
                                    ": grid cell size, cell frames and fps must be positive");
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
    if ((parse_numbered(n, "MANIFEST-", "", &id) && id != s->manifest_id_) ||
        n == kCurrentTmpFile) {
      env->remove_file(join_path(path, n)).ignore_error();
    }
  }
  *out = std::move(s);
  return Status::ok();
}

Status Store::open(Env* env, const std::string& path, OpenMode mode, size_t cache_bytes,
                   std::unique_ptr<Store>* out) {
  return open_keeping(env, path, mode, cache_bytes, false, out);
}

Status Store::open_with_history(Env* env, const std::string& path, size_t cache_bytes,
                                std::unique_ptr<Store>* out) {
  return open_keeping(env, path, OpenMode::kReadOnly, cache_bytes, true, out);
}

Status Store::open_keeping(Env* env, const std::string& path, OpenMode mode, size_t cache_bytes,
                           bool keep_history, std::unique_ptr<Store>* out) {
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
  HV_RETURN_IF_ERROR(s->refuse_lost_records());
  if (mode == OpenMode::kWriter) {
    // After a torn tail (a crash mid-append) nothing is collected at this open.
    const bool clean = s->torn_bytes_ == 0;
    if (s->store_id_.empty()) s->store_id_ = new_store_id();  // a store from before store ids
    HV_RETURN_IF_ERROR(s->rewrite_manifest());
    if (clean) HV_RETURN_IF_ERROR(s->remove_unreferenced_files());
  } else if (!keep_history) {
    s->release_history();
  }
  *out = std::move(s);
  return Status::ok();
}

void Store::release_history() {
  if (history_released_) return;
  base_segments_ = base_.segments();
  Version base;
  base.number = base_.number;
  base_ = std::move(base);
  for (CommittedEdit& c : log_) {
    c.edit = VersionEdit{};
    std::vector<std::string>().swap(c.packed);
  }
  history_released_ = true;
}

Status Store::repair(Env* env, const std::string& path, RepairReport* report) {
  *report = RepairReport{};
  std::unique_ptr<Store> s(new Store(env, path, OpenMode::kWriter, 1 << 20));
  HV_RETURN_IF_ERROR(env->lock_file(join_path(path, kLockFile), &s->lock_));
  HV_RETURN_IF_ERROR(s->load(report));
  // Segments of transactions whose records the manifest lost: kept, unread, and named in
  // the new manifest as orphans so the store opens again (nothing is removed).
  std::vector<std::pair<uint64_t, uint64_t>> lost;
  HV_RETURN_IF_ERROR(s->lost_record_segments(&lost));
  for (const auto& [id, txn] : lost) {
    s->orphans_.insert(id);
    report->dropped.push_back("transaction " + std::to_string(txn) +
                              ": its records are missing from the manifest "
                              "(after version " +
                              std::to_string(s->version()) + "); its segment " + segment_name(id) +
                              " is kept, unread: rerun the job or ingest that made it");
  }
  if (s->store_id_.empty()) s->store_id_ = new_store_id();
  HV_RETURN_IF_ERROR(s->rewrite_manifest());  // no garbage collection: nothing is removed
  report->manifest_written = s->manifest_file();
  return Status::ok();
}

Status Store::open_version(Env* env, const std::string& path, uint64_t version, size_t cache_bytes,
                           std::unique_ptr<Store>* out) {
  std::unique_ptr<Store> s;
  HV_RETURN_IF_ERROR(open_keeping(env, path, OpenMode::kReadOnly, cache_bytes, true, &s));
  if (version != s->version()) {
    auto v = std::make_shared<Version>();
    HV_RETURN_IF_ERROR(s->version_at(version, v.get()));
    s->current_ = std::move(v);
  }
  s->release_history();
  *out = std::move(s);
  return Status::ok();
}

// The manifest CURRENT names; a repair without a usable CURRENT takes the folder's newest.
Status Store::locate_manifest(RepairReport* salvage, uint64_t* mid) const {
  const std::string cpath = join_path(path_, kCurrentFile);
  std::string current;
  Status cs = env_->read_file(cpath, &current);
  if (cs.is_ok()) cs = decode_current(cpath, current, mid);
  if (cs.is_ok() || !salvage) return cs;
  std::vector<std::string> names;
  HV_RETURN_IF_ERROR(env_->list_dir(path_, &names));
  bool found = false;
  for (const std::string& n : names) {
    uint64_t id = 0;
    if (parse_numbered(n, "MANIFEST-", "", &id) && (!found || id > *mid)) *mid = id, found = true;
  }
  if (!found) return Status::corruption(path_ + ": cannot repair: no manifest in the folder");
  salvage->damage.push_back(cs.message() + "; repaired from " + manifest_name(*mid) +
                            ", the newest manifest");
  return Status::ok();
}

Status Store::load(RepairReport* salvage) {
  uint64_t mid = 0;
  HV_RETURN_IF_ERROR(locate_manifest(salvage, &mid));
  manifest_id_ = mid;
  replayed_manifest_id_ = mid;
  const std::string mpath = manifest_path(mid);
  std::string data;
  Status rs = env_->read_file(mpath, &data);
  if (rs.is_not_found()) {
    return Status::corruption(join_path(path_, kCurrentFile) + ": damaged store: it names " +
                              manifest_name(mid) + ", which is missing");
  }
  HV_RETURN_IF_ERROR(rs.with_context("reading manifest"));
  ManifestScan scan;
  if (salvage) {
    salvage_manifest(data, &scan);
    for (const auto& [lo, hi] : scan.damage) {
      salvage->damage.push_back(mpath + ": bytes " + std::to_string(lo) + ".." +
                                std::to_string(hi) + " are damaged and were skipped");
    }
  } else {
    HV_RETURN_IF_ERROR(scan_manifest(mpath, data, &scan));
  }
  torn_offset_ = scan.torn_offset;
  torn_bytes_ = scan.torn_bytes;

  Replay replay(this, mpath, salvage);
  for (const ManifestRecord& r : scan.records) {
    if (r.after_damage) replay.taint_open();
    const Status st = replay.apply(r);
    if (!st.is_ok()) {
      if (!salvage) return st;
      replay.skip(r, st);
    }
  }
  return replay.finish(!scan.damage.empty() && scan.damage.back().second == data.size());
}

void Store::mark_readable() {
  for (StoreVersion& v : history_) v.readable = v.version >= base_.number;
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
  auto add = [&](const ManifestRecordValue& r) { data += frame_manifest_record(encode_record(r)); };
  HeaderRecord header;
  header.store_id = store_id_;
  header.grid = options_.grid;
  header.units_per_metre = options_.units_per_metre;
  header.codec = options_.codec;
  header.zstd_level = options_.zstd_level;
  header.next_segment = next_segment_;
  header.next_txn = next_txn_;
  header.orphans = orphans_;
  add(header);
  // The oldest readable version as a snapshot, then every later commit's edit as it was:
  // the rewrite keeps every version readable (docs/format/store.md, "Versions").
  VersionEdit base = snapshot_of(base_);
  if (base_.number > 0 || !base.blocks.empty() || !base.frames.empty() ||
      !base.selections->empty() || base.next_id > 1 || !dead_segments_.empty()) {
    CheckpointRecord cp;
    cp.edit = std::move(base);
    cp.history.emplace();
    for (const StoreVersion& v : history_) {
      if (v.version <= base_.number) cp.history->push_back(v);
    }
    cp.dead = dead_segments_;
    add(BeginRecord{0, "snapshot", ""});
    add(cp);
    add(CommitRecord{0, ""});
  }
  const std::string no_blocks = pack_block_list({});
  for (const CommittedEdit& c : log_) {
    const StoreVersion& v = history_.at(c.version - 1);
    // The edit's fields and its first block list, then a checkpoint a further list (as
    // they were written: a transaction's checkpoints merge in order).
    CheckpointRecord cp;
    cp.txn = c.txn;
    cp.edit = c.edit;
    cp.short_revert = c.edit.revert_to >= oldest_readable_version() && c.edit.revert_to;
    cp.packed = c.packed.empty() ? no_blocks : c.packed[0];
    add(BeginRecord{c.txn, v.kind, ""});
    add(cp);
    for (size_t i = 1; !cp.short_revert && i < c.packed.size(); ++i) {
      CheckpointRecord more;
      more.txn = c.txn;
      more.packed = c.packed[i];
      add(more);
    }
    add(CommitRecord{c.txn, v.note});
  }
  if (pending_) {
    add(BeginRecord{pending_->info.id, pending_->info.kind, pending_->info.meta});
    CheckpointRecord cp;
    cp.txn = pending_->info.id;
    cp.progress = pending_->info.progress;
    // frames_done is the union of the checkpoints' frames, which the edit holds already.
    cp.edit = pending_->edit;
    cp.short_revert = pending_->edit.revert_to >= oldest_readable_version();
    add(cp);
  }
  const std::string mpath = manifest_path(new_id);
  std::unique_ptr<WritableFile> f;
  HV_RETURN_IF_ERROR(env_->new_writable_file(mpath, false, &f));
  Status s = f->append(data);
  if (s.is_ok()) s = f->sync();
  if (s.is_ok()) s = env_->sync_dir(path_);  // the new manifest exists before CURRENT names it
  if (s.is_ok())
    s = write_file_atomic(env_, join_path(path_, kCurrentFile), encode_current(new_id));
  if (!s.is_ok()) {
    f->close().ignore_error();
    env_->remove_file(mpath).ignore_error();
    return s.with_context(path_ + ": writing manifest");
  }
  manifest_ = std::move(f);
  manifest_id_ = new_id;
  format_read_ = kStoreFormatVersion;
  return Status::ok();
}

std::set<uint64_t> Store::retained_segments() const {
  std::set<uint64_t> live;
  if (pending_) live = pending_->segments;
  for (uint64_t id : history_released_ ? base_segments_ : base_.segments()) live.insert(id);
  for (const CommittedEdit& c : log_) live.insert(c.segments.begin(), c.segments.end());
  for (uint64_t id : current_->segments()) live.insert(id);
  return live;
}

Status Store::unreferenced_segments(std::set<uint64_t>* out) const {
  const std::set<uint64_t> live = retained_segments();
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
  if (!env_->file_size(file, &size).is_ok() || !env_->new_random_access_file(file, &f).is_ok())
    return false;
  if (size < 8 || !f->read(0, 8, &head).is_ok()) return false;
  const uint64_t len = decode_fixed32(head.data());
  if (len > size - 8 || len > (1u << 24) || !f->read(0, 8 + len, &head).is_ok()) return false;
  ManifestScan scan;
  if (!scan_manifest(file, head, &scan).is_ok() || scan.records.size() != 1) return false;
  ManifestRecordValue h;
  if (!decode_record(scan.records[0].payload, file, &h).is_ok()) return false;
  const auto* header = std::get_if<HeaderRecord>(&h);
  return header && header->store_id == store_id_;
}

Status Store::lost_record_segments(std::vector<std::pair<uint64_t, uint64_t>>* out) const {
  // A transaction's begin record is durable before it opens a segment, and records are
  // fsynced one by one, so a crash leaves only transactions the manifest knows. A sealed
  // segment of this store written by a transaction the manifest never saw begin means
  // whole records were lost from its end (a cut or restored manifest), not a crash.
  out->clear();
  if (store_id_.empty()) return Status::ok();
  std::set<uint64_t> unref;
  HV_RETURN_IF_ERROR(unreferenced_segments(&unref));
  for (uint64_t id : unref) {
    if (orphans_.count(id) || dead_segments_.count(id)) continue;
    SegmentEnds ends;
    if (!read_segment_ends(env_, segment_path(id), &ends).is_ok()) continue;
    if (ends.sealed && ends.store_id == store_id_ && ends.txn >= 0 &&
        static_cast<uint64_t>(ends.txn) >= next_txn_) {
      out->emplace_back(id, static_cast<uint64_t>(ends.txn));
    }
  }
  return Status::ok();
}

Status Store::refuse_lost_records() const {
  std::vector<std::pair<uint64_t, uint64_t>> lost;
  HV_RETURN_IF_ERROR(lost_record_segments(&lost));
  if (lost.empty()) return Status::ok();
  // A writer working beside this open (readers take no lock) may have begun a transaction
  // since the replay and sealed its first segment: its begin record was durable before
  // that segment existed, so the live manifest, read again now, names it.
  {
    std::string current, data;
    uint64_t live = 0;
    const std::string cpath = join_path(path_, kCurrentFile);
    ManifestScan scan;
    if (env_->read_file(cpath, &current).is_ok() && decode_current(cpath, current, &live).is_ok() &&
        env_->read_file(manifest_path(live), &data).is_ok() &&
        scan_manifest(manifest_path(live), data, &scan).is_ok()) {
      std::set<uint64_t> begun;
      uint64_t next = 0;
      for (const ManifestRecord& r : scan.records) {
        ManifestRecordValue rec;
        if (!decode_record(r.payload, manifest_path(live), &rec).is_ok()) continue;
        if (const auto* b = std::get_if<BeginRecord>(&rec)) begun.insert(b->txn);
        if (const auto* h = std::get_if<HeaderRecord>(&rec)) next = h->next_txn;
      }
      lost.erase(
          std::remove_if(lost.begin(), lost.end(),
                         [&](const auto& l) { return l.second < next || begun.count(l.second); }),
          lost.end());
    }
  }
  if (lost.empty()) return Status::ok();
  std::string segs;
  for (size_t i = 0; i < lost.size() && i < 4; ++i)
    segs += (i ? ", " : "") + segment_name(lost[i].first);
  if (lost.size() > 4) segs += " and " + std::to_string(lost.size() - 4) + " more";
  return Status::corruption(
      path_ + ": damaged store: " + segs + " (sealed, written by transaction " +
      std::to_string(lost.front().second) + ") belong to transactions " +
      manifest_name(manifest_id_) + " never saw begin: whole records after version " +
      std::to_string(version()) +
      " are missing from the manifest (lost commits); hv check --repair keeps the store as "
      "the manifest has it and sets those segments aside");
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
  // of a killed writer, the segments an interrupted hv compact named dead, superseded
  // manifests, CURRENT's temp file.
  std::set<uint64_t> unref;
  HV_RETURN_IF_ERROR(unreferenced_segments(&unref));
  for (uint64_t id : unref) {
    if (dead_segments_.count(id) || is_debris_segment(id))
      env_->remove_file(segment_path(id)).ignore_error();
  }
  dead_segments_.clear();  // gone: the next manifest need not name them
  std::vector<std::string> names;
  HV_RETURN_IF_ERROR(env_->list_dir(path_, &names));
  for (const std::string& n : names) {
    uint64_t id = 0;
    const std::string file = join_path(path_, n);
    // The manifest this open replayed cleanly and then superseded is ours whatever its
    // header says (a format 1 store's has no store id).
    if (parse_numbered(n, "MANIFEST-", "", &id) && id != manifest_id_ &&
        (id == replayed_manifest_id_ || manifest_of_this_store(file))) {
      env_->remove_file(file).ignore_error();
    } else if (n == kCurrentTmpFile) {
      env_->remove_file(file).ignore_error();
    }
  }
  return Status::ok();
}

Status Store::append_record(const std::string& payload) {
  if (!sticky_error_.is_ok()) return sticky_error_;
  Status s = manifest_->append(frame_manifest_record(payload));
  if (s.is_ok()) s = manifest_->sync();
  if (!s.is_ok())
    sticky_error_ = s.with_context(path_ + ": manifest write failed; reopen the store");
  return s.is_ok() ? s : sticky_error_;
}

Status Store::begin_txn(const std::string& kind, const std::string& meta) {
  if (mode_ != OpenMode::kWriter) return Status::invalid_argument(path_ + ": opened read-only");
  if (pending_) {
    return Status::busy(path_ + ": an unfinished '" + pending_->info.kind +
                        "' transaction is pending");
  }
  auto t = std::make_unique<Pending>();
  t->info.id = next_txn_;
  t->info.kind = kind;
  t->info.meta = meta;
  HV_RETURN_IF_ERROR(append_record(encode_record(BeginRecord{t->info.id, kind, meta})));
  ++next_txn_;
  pending_ = std::move(t);
  return Status::ok();
}

Status Store::begin(const std::string& kind, const std::string& meta, Txn* out) {
  HV_RETURN_IF_ERROR(begin_txn(kind, meta));
  *out = Txn(this);
  return Status::ok();
}

Store::Txn& Store::Txn::operator=(Txn&& o) noexcept {
  if (this != &o) {
    end();
    store_ = o.store_;
    o.store_ = nullptr;
  }
  return *this;
}

Status Store::Txn::commit() {
  if (!store_) return Status::invalid_argument("commit of a transaction that is not open");
  HV_RETURN_IF_ERROR(store_->commit_txn());
  store_ = nullptr;
  return Status::ok();
}

Status Store::Txn::abort() {
  if (!store_) return Status::ok();
  Store* s = store_;
  store_ = nullptr;
  return s->abort_txn();
}

void Store::Txn::end() {
  // An error path's abort: if it fails too (the disk is gone), the next writer's open
  // forgets the transaction and removes its segments all the same.
  abort().ignore_error();
}

const std::vector<BlockRef>& Store::pending_blocks() const {
  static const std::vector<BlockRef> kNone;
  return pending_ ? pending_->edit.blocks : kNone;
}

Status Store::append_block(const EncodedBlock& block) {
  if (!pending_) return Status::invalid_argument(path_ + ": append_block outside a transaction");
  if (!sticky_error_.is_ok()) return sticky_error_;
  Status s;
  if (!segment_) {
    // A tile's index holds segment numbers in 32 bits (TileBlock).
    if (next_segment_ > std::numeric_limits<uint32_t>::max()) {
      return Status::invalid_argument(
          path_ + ": segment numbers are used up (2^32); hv compact cannot renumber them");
    }
    segment_id_ = next_segment_++;
    s = env_->new_writable_file(segment_path(segment_id_), false, &segment_);
    const std::string head = segment_header(store_id_, pending_->info.id);
    if (s.is_ok()) s = segment_->append(head);
    segment_size_ = head.size();
    pending_->segments.insert(segment_id_);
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
  pending_->unsynced.blocks.push_back(ref);
  segment_size_ += block.bytes.size();
  return Status::ok();
}

Status Store::close_segment() {
  if (!segment_) return Status::ok();
  spdlog::debug("{}: sealing segment {} ({} bytes)", path_, segment_path(segment_id_),
                segment_size_);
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
  pending_->unsynced.frames.insert(frames.begin(), frames.end());
  CheckpointRecord cp;
  cp.txn = pending_->info.id;
  cp.progress = progress;
  cp.short_revert = pending_->unsynced.revert_to != 0;
  cp.packed = pack_block_list(pending_->unsynced.blocks);
  cp.edit = std::move(pending_->unsynced);  // lent to the record, and back: no copy of its blocks
  const std::string record = encode_record(cp);
  pending_->unsynced = std::move(cp.edit);
  HV_RETURN_IF_ERROR(append_record(record));
  std::string& packed = cp.packed;
  if (pending_->unsynced.reset) pending_->packed.clear();
  if (!pending_->unsynced.blocks.empty()) pending_->packed.push_back(std::move(packed));
  pending_->info.blocks += pending_->unsynced.blocks.size();
  pending_->info.frames_done.insert(frames.begin(), frames.end());
  pending_->info.progress = progress;
  pending_->edit.merge(pending_->unsynced);
  pending_->unsynced = VersionEdit{};
  return Status::ok();
}

Status Store::commit_txn() {
  if (!pending_) return Status::invalid_argument(path_ + ": commit outside a transaction");
  if (segment_ || !pending_->unsynced.empty())
    HV_RETURN_IF_ERROR(checkpoint({}, pending_->info.progress));
  HV_RETURN_IF_ERROR(append_record(encode_record(CommitRecord{pending_->info.id, commit_note_})));
  // Durable: the new version is published. The old one's segments stay (hv compact).
  history_.push_back(StoreVersion{version() + 1, pending_->info.kind, commit_note_});
  spdlog::info("{}: committed version {} ({}, {} blocks, {} frames)", path_, version(),
               pending_->info.kind, pending_->info.blocks, pending_->info.frames_done.size());
  auto v = std::make_shared<Version>(*current_);
  apply_edit(pending_->edit, v.get());
  v->number = version();
  // Tiles that changed leave the cache: both indexes walked in key order.
  for (size_t i = 0, j = 0; i < current_->tiles.size(); ++i) {
    const TileKey& k = current_->tiles.key(i);
    while (j < v->tiles.size() && v->tiles.key(j) < k) ++j;
    const TileMeta& m = current_->tiles.meta(i);
    if (j == v->tiles.size() || v->tiles.key(j) != k || v->tiles.meta(j).content != m.content)
      cache_->erase(k, m.content);
  }
  log_.push_back(committed(pending_->info.id, v->number, std::move(pending_->edit),
                           std::move(pending_->packed)));
  current_ = std::move(v);
  pending_.reset();
  return Status::ok();
}

Status Store::replace_tile(const TileKey& key) {
  if (!pending_) return Status::invalid_argument(path_ + ": replace_tile outside a transaction");
  if (!pending_->edit.replaced.count(key)) pending_->unsynced.replaced.insert(key);
  return Status::ok();
}

const std::vector<Eigen::Matrix4d>& Store::objects() const {
  if (pending_ && pending_->unsynced.objects) return *pending_->unsynced.objects;
  if (pending_ && pending_->edit.objects) return *pending_->edit.objects;
  return current_->objects;
}

Status Store::add_object(const Eigen::Matrix4d& to_capture, uint32_t* id) {
  if (!pending_) return Status::invalid_argument(path_ + ": add_object outside a transaction");
  std::vector<Eigen::Matrix4d> objs = objects();
  *id = static_cast<uint32_t>(objs.size());
  objs.push_back(to_capture);
  pending_->unsynced.objects = std::move(objs);
  return Status::ok();
}

Status Store::set_rig(const std::vector<Camera>& cameras) {
  if (!pending_) return Status::invalid_argument(path_ + ": set_rig outside a transaction");
  pending_->unsynced.rig = cameras;
  return Status::ok();
}

void Store::set_commit_note(const std::string& note) { commit_note_ = note; }

uint64_t Store::pending_next_id() const {
  return std::max({current_->next_id, pending_->edit.next_id, pending_->unsynced.next_id});
}

Status Store::allocate_ids(uint64_t n, uint64_t* first) {
  if (!pending_) return Status::invalid_argument(path_ + ": allocate_ids outside a transaction");
  const uint64_t next = pending_next_id();
  if (n > (kIdMadeByEdit - 1) - next)
    return Status::invalid_argument(path_ + ": sample ids exhausted");
  *first = kIdMadeByEdit | next;
  if (n > 0) pending_->unsynced.next_id = next + n;
  return Status::ok();
}

Status Store::set_selections(const std::map<std::string, SelectionInfo>& selections) {
  if (!pending_) return Status::invalid_argument(path_ + ": set_selections outside a transaction");
  pending_->unsynced.selections = selections;
  return Status::ok();
}

Status Store::abort_txn() {
  if (!pending_) return Status::ok();
  if (segment_) {
    segment_->close().ignore_error();
    segment_.reset();
  }
  HV_RETURN_IF_ERROR(append_record(encode_record(AbortRecord{pending_->info.id})));
  for (uint64_t id : pending_->segments) env_->remove_file(segment_path(id)).ignore_error();
  pending_.reset();
  return Status::ok();
}

// --- versions ---

uint64_t Store::oldest_readable_version() const {
  if (history_.empty()) return 0;
  return base_.number > 0 ? base_.number : 1;
}

Status Store::version_at(uint64_t n, Version* out) const {
  const uint64_t oldest = oldest_readable_version();
  const std::string range = history_.empty() ? "it has no versions"
                            : oldest == version()
                                ? "version " + std::to_string(oldest) + " is the only one readable"
                                : "versions " + std::to_string(oldest) + " to " +
                                      std::to_string(version()) + " are readable";
  if (n > version() || n == 0) {
    return Status::invalid_argument(path_ + ": no version " + std::to_string(n) + " (" + range +
                                    "; hv log " + path_ + " lists them)");
  }
  if (n < oldest) {
    return Status::invalid_argument(path_ + ": version " + std::to_string(n) +
                                    " was dropped by hv compact (" + range + ")");
  }
  if (history_released_)
    return Status::invalid_argument(path_ + ": opened to read its latest version only");
  *out = base_;
  for (const CommittedEdit& c : log_) {
    if (c.version > n) break;
    VersionEdit e;
    HV_RETURN_IF_ERROR(unpacked(c, &e));
    apply_edit(e, out);
    out->number = c.version;
  }
  return Status::ok();
}

Status Store::revert_to(uint64_t n) {
  if (!pending_) return Status::invalid_argument(path_ + ": revert_to outside a transaction");
  if (!pending_->edit.empty() || !pending_->unsynced.empty() || segment_) {
    return Status::invalid_argument(path_ +
                                    ": revert_to in a transaction that has written already");
  }
  Version v;
  HV_RETURN_IF_ERROR(version_at(n, &v));
  pending_->unsynced = snapshot_of(v);
  pending_->unsynced.revert_to = n;
  return Status::ok();
}

Status Store::compact(uint64_t keep, CompactReport* report, bool dry_run) {
  *report = CompactReport{};
  report->dry_run = dry_run;
  if (mode_ != OpenMode::kWriter && !dry_run)
    return Status::invalid_argument(path_ + ": opened read-only");
  if (pending_) {
    return Status::busy(path_ + ": an unfinished '" + pending_->info.kind +
                        "' transaction is pending (resume or discard it first)");
  }
  if (keep == 0)
    return Status::invalid_argument(path_ + ": compact must keep at least the latest version");
  report->oldest_before = report->oldest_after = oldest_readable_version();
  const uint64_t latest = version();
  if (latest < keep || latest - keep + 1 <= report->oldest_before)
    return Status::ok();  // nothing to drop
  const uint64_t new_base = latest - keep + 1;
  Version base;
  HV_RETURN_IF_ERROR(version_at(new_base, &base));
  std::set<uint64_t> dropped = base_.segments();
  std::set<uint64_t> kept = base.segments();
  for (const CommittedEdit& c : log_)
    (c.version <= new_base ? dropped : kept).insert(c.segments.begin(), c.segments.end());
  std::set<uint64_t> dead;
  std::set_difference(dropped.begin(), dropped.end(), kept.begin(), kept.end(),
                      std::inserter(dead, dead.end()));
  // What goes: the samples of the dropped versions' blocks in dead segments, each block once.
  std::set<std::pair<uint64_t, uint64_t>> counted;
  for (uint64_t n = report->oldest_before; n < new_base; ++n) {
    Version old;
    HV_RETURN_IF_ERROR(version_at(n, &old));
    for (size_t i = 0; i < old.tiles.size(); ++i) {
      for (const TileBlock& b : old.tiles.meta(i).blocks) {
        if (dead.count(b.segment) && counted.emplace(b.segment, b.offset).second)
          report->samples_freed += b.count;
      }
    }
  }
  if (dry_run) {
    for (uint64_t id : dead) {
      uint64_t size = 0;
      if (!env_->file_size(segment_path(id), &size).is_ok()) continue;
      ++report->segments_removed;
      report->bytes_freed += size;
    }
    report->oldest_after = new_base;
    return Status::ok();
  }
  base_ = std::move(base);
  log_.erase(std::remove_if(log_.begin(), log_.end(),
                            [&](const CommittedEdit& c) { return c.version <= new_base; }),
             log_.end());
  mark_readable();
  // The new manifest names the dead segments before they go, so a compact killed half-way
  // is finished by the next writer's open (remove_unreferenced_files).
  dead_segments_ = dead;
  const uint64_t old_manifest = manifest_id_;
  HV_RETURN_IF_ERROR(rewrite_manifest());
  env_->remove_file(manifest_path(old_manifest)).ignore_error();
  for (uint64_t id : dead) {
    {
      std::lock_guard<std::mutex> l(files_mu_);
      open_segments_.erase(id);
    }
    uint64_t size = 0;
    if (!env_->file_size(segment_path(id), &size).is_ok()) continue;
    if (env_->remove_file(segment_path(id)).is_ok()) {
      ++report->segments_removed;
      report->bytes_freed += size;
    }
  }
  dead_segments_.clear();
  report->oldest_after = oldest_readable_version();
  return Status::ok();
}

Status Store::release_writer() {
  if (mode_ != OpenMode::kWriter) return Status::ok();
  if (pending_)
    return Status::busy(path_ + ": an unfinished '" + pending_->info.kind +
                        "' transaction is pending");
  if (segment_) segment_->close().ignore_error();
  segment_.reset();
  if (manifest_) manifest_->close().ignore_error();
  manifest_.reset();
  lock_.reset();
  mode_ = OpenMode::kReadOnly;
  release_history();
  return Status::ok();
}

std::vector<TileKey> Store::tile_keys_in_cells(int32_t t_lo, int32_t t_hi) const {
  if (t_hi < t_lo) return {};
  constexpr int32_t kMin = std::numeric_limits<int32_t>::min();
  // Keys sort by t first, so a time-cell range is one contiguous run.
  const std::vector<TileKey>& keys = current_->tiles.keys();
  const auto lo = std::lower_bound(keys.begin(), keys.end(), TileKey{kMin, kMin, kMin, t_lo});
  const auto hi = t_hi == std::numeric_limits<int32_t>::max()
                      ? keys.end()
                      : std::lower_bound(lo, keys.end(), TileKey{kMin, kMin, kMin, t_hi + 1});
  return std::vector<TileKey>(lo, hi);
}

std::vector<TileKey> Store::tile_keys_in_time(double t0, double t1) const {
  const Grid& g = options_.grid;
  return tile_keys_in_cells(g.cell_of_frame(g.frame_of_time(t0)),
                            g.cell_of_frame(g.frame_of_time(t1)));
}

const TileMeta* Store::tile_meta(const TileKey& key) const { return current_->tile(key); }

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

Status Store::missing_segment(const std::string& where) const {
  // A reader whose store was compacted under it (hv compact dropped the version it reads)
  // finds a newer manifest live: not damage, and the reader is told what happened.
  std::string current;
  uint64_t live = 0;
  if (mode_ == OpenMode::kReadOnly &&
      env_->read_file(join_path(path_, kCurrentFile), &current).is_ok() &&
      decode_current(path_, current, &live).is_ok() && live != manifest_id_) {
    return Status::busy(
        where + ": the segment is gone: another hv rewrote the store while this one read version " +
        std::to_string(current_->number) + " (hv compact dropped it, or a writer committed and " +
        "compacted); rerun, and give hv compact a --keep that spares versions still being read");
  }
  return Status::corruption(where + ": damaged store: the segment the manifest names is missing");
}

Status Store::read_block(const BlockRef& b, std::vector<Hypersurfel>* out) const {
  const std::string where = segment_path(b.segment) + " @" + std::to_string(b.offset);
  const RandomAccessFile* f = nullptr;
  Status s = open_segment_for_read(b.segment, &f);
  if (s.is_not_found()) return missing_segment(where);
  HV_RETURN_IF_ERROR(s);
  uint64_t size = 0;
  s = env_->file_size(segment_path(b.segment), &size);
  if (s.is_not_found()) return missing_segment(where);
  HV_RETURN_IF_ERROR(s);
  if (b.offset + b.size > size) {
    return Status::corruption(where + ": damaged: the block needs bytes up to " +
                              std::to_string(b.offset + b.size) + " but the segment has " +
                              std::to_string(size) + " (truncated)");
  }
  std::string bytes;
  HV_RETURN_IF_ERROR(f->read(b.offset, b.size, &bytes));
  const size_t before = out->size();
  HV_RETURN_IF_ERROR(decode_tile_block(bytes, options_.grid, b.key, where, out));
  if (out->size() - before != b.count) {
    return Status::corruption(where + ": damaged: the block holds " +
                              std::to_string(out->size() - before) +
                              " samples, the manifest says " + std::to_string(b.count));
  }
  return Status::ok();
}

Status Store::read_tile(const Version& version, const TileKey& key, TileCache::Handle* out) const {
  const TileMeta* meta = version.tile(key);
  if (!meta) return Status::not_found(path_ + ": no tile " + key.to_string());
  *out = cache_->lookup(key, meta->content);
  if (*out) return Status::ok();
  auto tile = std::make_shared<Tile>();
  tile->key = key;
  tile->content = meta->content;
  tile->surfels.reserve(meta->count);
  for (const TileBlock& b : meta->blocks)
    HV_RETURN_IF_ERROR(read_block(b.ref(key), &tile->surfels));
  tile->index_time_runs();
  *out = cache_->insert(std::move(tile));
  return Status::ok();
}

TileCache::Handle Store::cached_tile(const TileKey& key) const {
  const TileMeta* meta = current_->tile(key);
  return meta ? cache_->lookup(key, meta->content) : TileCache::Handle();
}

// A block's cache entry is keyed by its tile's key and the block's own content hash.
static uint64_t block_content(const BlockRef& block) {
  return content_hash(std::array<TileBlock, 1>{TileBlock::of(block)});  // no allocation a block
}

TileCache::Handle Store::cached_block(const BlockRef& block) const {
  return cache_->lookup(block.key, block_content(block));
}

Status Store::read_block_cached(const BlockRef& block, TileCache::Handle* out) const {
  const uint64_t content = block_content(block);
  *out = cache_->lookup(block.key, content);
  if (*out) return Status::ok();
  auto tile = std::make_shared<Tile>();
  tile->key = block.key;
  tile->content = content;
  tile->surfels.reserve(block.count);
  HV_RETURN_IF_ERROR(read_block(block, &tile->surfels));
  tile->index_time_runs();
  *out = cache_->insert(std::move(tile));
  return Status::ok();
}

StoreSummary Store::summary() const {
  StoreSummary s;
  s.options = options_;
  s.frames = current_->frames;
  const std::set<uint64_t> segs = current_->segments();
  for (size_t i = 0; i < current_->tiles.size(); ++i) {
    const TileMeta& m = current_->tiles.meta(i);
    ++s.tiles;
    s.blocks += m.blocks.size();
    s.hypersurfels += m.count;
    s.bounds.extend(m.bounds);
  }
  s.segments = segs.size();
  for (uint64_t id : segs) {
    uint64_t size = 0;
    if (env_->file_size(segment_path(id), &size).is_ok()) s.bytes_on_disk += size;
  }
  uint64_t msize = 0;
  if (env_->file_size(manifest_path(manifest_id_), &msize).is_ok()) s.bytes_on_disk += msize;
  for (uint64_t id : retained_segments()) {
    uint64_t size = 0;
    if (!segs.count(id) && env_->file_size(segment_path(id), &size).is_ok())
      s.history_bytes += size;
  }
  if (pending_) {
    s.has_pending = true;
    s.pending = pending_->info;
  }
  s.selections = current_->selections;
  s.version = version();
  s.viewing = current_->number;
  s.oldest_version = oldest_readable_version();
  for (const Camera& c : current_->rig) s.cameras.push_back(c.name);
  s.store_id = store_id_;
  s.format_version = format_read_;
  s.torn_tail_offset = torn_offset_;
  s.torn_tail_bytes = torn_bytes_;
  return s;
}

}  // namespace hv
