// Store::Replay: the manifest's records applied in order to rebuild a store's versions and
// its pending transaction (Store::load), and a repair's bookkeeping of what it drops.
// Format: docs/format/store.md.
#include "store/src/manifest_replay.h"

#include <algorithm>
#include <limits>
#include <nlohmann/json.hpp>

namespace hv {

Store::Replay::Replay(Store* store, std::string mpath, RepairReport* salvage)
    : store_(store), mpath_(std::move(mpath)), salvage_(salvage) {}

Status Store::Replay::damaged(const ManifestRecord& r, const std::string& what) const {
  return Status::corruption(mpath_ + ": damaged at offset " + std::to_string(r.offset) + ": " +
                            what);
}

void Store::Replay::taint_open() {
  for (auto& [id, t] : open_) t.tainted = true;
}

Status Store::Replay::apply(const ManifestRecord& r) {
  ManifestRecordValue record;
  Status st = decode_record(r.payload, mpath_, &record);
  if (!st.is_ok()) return st.is_corruption() ? damaged(r, st.message()) : st;
  if (!std::holds_alternative<HeaderRecord>(record) && !have_header_)
    return damaged(r, "the first record is not the header");
  if (const auto* h = std::get_if<HeaderRecord>(&record)) return header(r, *h);
  if (const auto* b = std::get_if<BeginRecord>(&record)) return begin(r, *b);
  if (auto* c = std::get_if<CheckpointRecord>(&record)) return checkpoint(r, c);
  if (const auto* cm = std::get_if<CommitRecord>(&record)) return commit(r, *cm);
  if (const auto* ab = std::get_if<AbortRecord>(&record)) {
    if (!open_.erase(ab->txn)) return damaged(r, "abort of a transaction that never began");
  }
  return Status::ok();
}

Status Store::Replay::header(const ManifestRecord& r, const HeaderRecord& h) {
  if (have_header_) return damaged(r, "a second header record");
  if (h.format < kOldestStoreFormatVersion || h.format > kStoreFormatVersion) {
    return Status::invalid_argument(mpath_ + ": store format " + std::to_string(h.format) +
                                    " is not supported (this hv reads formats " +
                                    std::to_string(kOldestStoreFormatVersion) + " to " +
                                    std::to_string(kStoreFormatVersion) + ")");
  }
  Store& s = *store_;
  s.format_read_ = h.format;
  s.options_.grid = h.grid;
  s.options_.units_per_metre = h.units_per_metre;
  s.options_.codec = h.codec;
  s.options_.zstd_level = h.zstd_level;
  if (!(s.options_.grid.cell_size > 0) || s.options_.grid.cell_frames <= 0 ||
      !(s.options_.grid.fps > 0)) {
    return damaged(r, "the grid is not positive");
  }
  s.next_segment_ = std::max(s.next_segment_, h.next_segment);
  s.next_txn_ = std::max(s.next_txn_, h.next_txn);
  s.orphans_.insert(h.orphans.begin(), h.orphans.end());
  s.store_id_ = h.store_id;
  have_header_ = true;
  return Status::ok();
}

Status Store::Replay::begin(const ManifestRecord& r, const BeginRecord& b) {
  if (open_.count(b.txn)) return damaged(r, "txn " + std::to_string(b.txn) + " begins twice");
  OpenTxn& t = open_[b.txn];
  t.info.id = b.txn;
  t.info.kind = b.kind;
  t.info.meta = b.meta;
  store_->next_txn_ = std::max(store_->next_txn_, b.txn + 1);
  return Status::ok();
}

Status Store::Replay::checkpoint(const ManifestRecord& r, CheckpointRecord* c) {
  auto it = open_.find(c->txn);
  if (it == open_.end()) return damaged(r, "checkpoint of a transaction that never began");
  OpenTxn& t = it->second;
  VersionEdit& piece = c->edit;
  std::string& packed = c->packed;
  if (c->short_revert) {  // rebuild the version it names
    Version v;
    const Status vs = store_->version_at(piece.revert_to, &v);
    if (!vs.is_ok())
      return damaged(r, "a revert to a version that cannot be read: " + vs.message());
    piece = snapshot_of(v);
    piece.revert_to = v.number;
    packed.clear();
  }
  if (piece.reset) t.packed.clear();  // as merge() drops the blocks before a reset
  if (!packed.empty()) t.packed.push_back(std::move(packed));
  for (const BlockRef& blk : piece.blocks) {
    if (blk.segment > std::numeric_limits<uint32_t>::max()) {
      return damaged(r, "a block in segment " + std::to_string(blk.segment) + ", beyond 2^32");
    }
    store_->next_segment_ = std::max(store_->next_segment_, blk.segment + 1);
  }
  t.info.frames_done.insert(piece.frames.begin(), piece.frames.end());
  t.info.progress = c->progress;
  t.edit.merge(piece);
  if (c->history) {
    t.has_history = true;
    t.history.insert(t.history.end(), c->history->begin(), c->history->end());
  }
  store_->dead_segments_.insert(c->dead.begin(), c->dead.end());
  return Status::ok();
}

Status Store::Replay::commit(const ManifestRecord& r, const CommitRecord& cm) {
  auto it = open_.find(cm.txn);
  if (it == open_.end()) return damaged(r, "commit of a transaction that never began");
  OpenTxn& t = it->second;
  if (t.tainted) {
    drop(t, "committed, but damage fell inside it");
    if (!first_dropped_) first_dropped_ = t.info.id;
    open_.erase(it);
    return Status::ok();
  }
  if (first_dropped_) {
    drop(t, "committed after transaction " + std::to_string(*first_dropped_) +
                ", which was dropped, so it may read or replace what that one wrote");
    open_.erase(it);
    return Status::ok();
  }
  Store& s = *store_;
  if (t.has_history) {  // the snapshot: the oldest readable version
    t.edit.reset = true;
    apply_edit(t.edit, &work_);
    s.history_ = t.history;
    work_.number = s.version();
    s.base_ = work_;
    s.log_.clear();
  } else {
    s.history_.push_back(StoreVersion{s.version() + 1, t.info.kind, cm.note});
    apply_edit(t.edit, &work_);
    work_.number = s.version();
    s.log_.push_back(committed(t.info.id, work_.number, std::move(t.edit), std::move(t.packed)));
  }
  open_.erase(it);
  return Status::ok();
}

void Store::Replay::drop(const OpenTxn& t, const std::string& why) {
  salvage_->dropped.push_back("transaction " + std::to_string(t.info.id) + " ('" + t.info.kind +
                              "', " + std::to_string(t.edit.blocks.size()) + " blocks, " +
                              std::to_string(t.info.frames_done.size()) + " frames): " + why);
}

void Store::Replay::skip(const ManifestRecord& r, const Status& why) {
  salvage_->damage.push_back(why.message() + "; the record was skipped");
  // The transaction the record belongs to, if its JSON still says, is no longer intact.
  const nlohmann::json rec =
      nlohmann::json::parse(r.payload.begin(), r.payload.end(), nullptr, false);
  if (rec.is_object() && rec.contains("txn") && rec["txn"].is_number_unsigned()) {
    auto it = open_.find(rec["txn"].get<uint64_t>());
    if (it != open_.end()) it->second.tainted = true;
  }
}

void Store::Replay::settle_unfinished(bool damage_at_end) {
  if (damage_at_end) taint_open();  // damage after the last intact record
  for (auto it = open_.begin(); it != open_.end();) {
    if (it->second.tainted) {
      drop(it->second, "unfinished, and damage fell inside it");
      it = open_.erase(it);
    } else {
      ++it;
    }
  }
  while (open_.size() > 1) {  // keep the newest unfinished transaction
    drop(open_.begin()->second, "unfinished, and a later one began");
    open_.erase(open_.begin());
  }
  if (first_dropped_ && !open_.empty()) {
    drop(open_.begin()->second, "unfinished, and it began after transaction " +
                                    std::to_string(*first_dropped_) + ", which was dropped");
    open_.clear();
  }
}

Status Store::Replay::finish(bool damage_at_end) {
  if (!have_header_) return Status::corruption(mpath_ + ": damaged: no header record");
  if (salvage_) settle_unfinished(damage_at_end);
  if (open_.size() > 1)
    return Status::corruption(mpath_ + ": damaged: more than one unfinished transaction");
  Store& s = *store_;
  // Before format 4 a commit removed the segments it made dead: only the latest version
  // reads. (A repair keeps every version it kept readable.)
  if (s.format_read_ < 4) {
    s.base_ = work_;
    s.log_.clear();
  }
  s.mark_readable();
  work_.tiles.shrink_to_fit();  // replay grew it by doubling
  s.current_ = std::make_shared<Version>(std::move(work_));
  if (!open_.empty()) {
    OpenTxn& t = open_.begin()->second;
    s.pending_ = std::make_unique<Pending>();
    s.pending_->info = t.info;
    s.pending_->info.blocks = t.edit.blocks.size();
    for (const BlockRef& b : t.edit.blocks) s.pending_->segments.insert(b.segment);
    s.pending_->edit = std::move(t.edit);
    s.pending_->packed = std::move(t.packed);
  }
  return Status::ok();
}

}  // namespace hv
