#pragma once
// Store: the on-disk spacetime tile store of hypersurfels (the public face of store/).
// Format: docs/format/store.md (version kStoreFormatVersion).
//
// A store is a directory of immutable segment files holding tile blocks, a manifest log
// naming which blocks exist, and CURRENT naming the live manifest. Writes happen inside a
// transaction (txn): blocks are appended to segments, checkpoint() makes them durable and
// records progress (so a killed writer can resume), and only commit_txn() makes them
// visible to readers. A store that a failed or killed job wrote to therefore reads
// exactly as it did before the job.
//
// Thread-safety: read_tile(), summary() and the other const readers may be called from
// many threads at once. Writing (append_block, checkpoint, commit_txn, abort_txn) is for
// one thread at a time. One writer per store across processes, enforced by a file lock.

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <unordered_map>
#include <vector>

#include "store/base/status.h"
#include "store/env.h"
#include "store/model/camera.h"
#include "store/model/grid.h"
#include "store/model/hypersurfel.h"
#include "store/tile_cache.h"
#include "store/tile_codec.h"
#include "store/version.h"

namespace hv {

// 2: store ids, sealed segments, CURRENT with a checksum. 3: sample ids and objects in
// tile blocks (block version 2), the edit id counter. 4: every version stays readable
// (the manifest keeps each commit's edit; segments stay until hv compact). 5: tile blocks
// of version 3 (tangents predicted from the rig), so an older hv refuses the store instead
// of calling its blocks damaged. 6: packed block lists in checkpoints and the lossy tile
// codec (codec 2), likewise. 7: tile blocks of version 4 (sparse tangent residuals),
// likewise. Versions 1 to 3 are read (only their latest version), 4 to 6 whole; a writer
// rewrites the manifest as version 7. docs/format/store.md.
constexpr int kStoreFormatVersion = 8;
constexpr int kOldestStoreFormatVersion = 1;

struct StoreOptions {
  Grid grid;
  double units_per_metre = 1.0;  // scene units in one metre (1 for metric captures)
  TileCodec codec = TileCodec::kZstd;
  int zstd_level = 1;  // size barely changes with the level on float columns (PERFORMANCE.md)
};

enum class OpenMode { kReadOnly, kWriter };

// The unfinished transaction a writer left behind (killed, or failed on bad input).
struct PendingTxn {
  uint64_t id = 0;
  std::string kind;  // e.g. "ingest"
  std::string meta;  // JSON text chosen by the writer (ingest: capture fingerprint)
  std::set<int32_t> frames_done;
  std::string progress;  // JSON text of the last checkpoint
  uint64_t blocks = 0;
};

// One committed version of the store: the transaction that made it (hv log).
struct StoreVersion {
  uint64_t version = 0;  // 1, 2, ... in commit order
  std::string kind;      // "ingest", "select", "edit", ...
  std::string note;      // JSON text the writer attached (the job step that made it), or ""
  bool readable = true;  // false once hv compact dropped its data
};

// What Store::compact() did.
struct CompactReport {
  bool dry_run = false;                          // nothing was changed: what compact would free
  uint64_t oldest_before = 0, oldest_after = 0;  // the oldest readable version
  uint64_t segments_removed = 0;
  uint64_t bytes_freed = 0;
  uint64_t samples_freed =
      0;  // hypersurfels in the removed segments (only dropped versions read them)
};

struct StoreSummary {
  int format_version = kStoreFormatVersion;  // of the manifest as read
  StoreOptions options;
  std::set<int32_t> frames;
  Bounds4 bounds;
  uint64_t tiles = 0;
  uint64_t blocks = 0;
  uint64_t hypersurfels = 0;
  uint64_t bytes_on_disk = 0;  // segments referenced by the visible version + manifest
  uint64_t segments = 0;
  bool has_pending = false;
  PendingTxn pending;
  std::map<std::string, SelectionInfo> selections;
  uint64_t version = 0;         // the latest committed version (hv log)
  uint64_t viewing = 0;         // the version read (Store::open_version), or the latest
  uint64_t oldest_version = 0;  // the oldest readable one (hv compact moves it)
  uint64_t history_bytes = 0;   // segment bytes only earlier versions need (hv compact frees them)
  std::vector<std::string> cameras;  // names of the recorded capture rig
  std::string store_id;  // 16 hex digits; "" for a store never opened by a writer since ids
  uint64_t torn_tail_offset = 0;  // an interrupted append at the manifest's end, ignored
  uint64_t torn_tail_bytes = 0;   // (0: none)
  double bytes_per_hypersurfel() const {
    return hypersurfels ? static_cast<double>(bytes_on_disk) / hypersurfels : 0.0;
  }
  std::string to_string() const;
};

// What Store::repair() salvaged and what it could not.
struct RepairReport {
  std::vector<std::string> damage;   // damaged bytes or records skipped, with file and offset
  std::vector<std::string> dropped;  // transactions left out because damage fell inside them
  std::string manifest_written;      // the new live manifest
};

class Store {
 public:
  ~Store();
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  // True if `path` holds a store (a CURRENT file).
  static bool exists(Env* env, const std::string& path);
  // Creates a new, empty store and opens it as writer. InvalidArgument if one exists;
  // Corruption if the folder holds store files but no CURRENT (a damaged store).
  static Status create(Env* env, const std::string& path, const StoreOptions& options,
                       size_t cache_bytes, std::unique_ptr<Store>* out);
  // Opens an existing store. Corruption (naming the file, offset and what is wrong) for
  // any damage; only a torn tail (an append a crash interrupted) is skipped. A writer
  // takes the lock and replays before it writes anything, rewrites the manifest as a
  // compact snapshot and, only after a clean replay, removes the files this store wrote
  // that no version names (left by a killed writer). docs/format/store.md.
  static Status open(Env* env, const std::string& path, OpenMode mode, size_t cache_bytes,
                     std::unique_ptr<Store>* out);
  // Opens read-only, reading version `version` (1 = the first commit) instead of the
  // latest. InvalidArgument, naming the readable range, for a version that does not
  // exist or that hv compact dropped.
  static Status open_version(Env* env, const std::string& path, uint64_t version,
                             size_t cache_bytes, std::unique_ptr<Store>* out);
  // Opens read-only keeping every readable version's history (version_at, compact's
  // dry run); takes no lock and writes nothing.
  static Status open_with_history(Env* env, const std::string& path, size_t cache_bytes,
                                  std::unique_ptr<Store>* out);

  // hv check --repair: replays a damaged manifest, skipping damaged bytes and records
  // and every transaction that damage fell inside, and writes what is intact as a new
  // manifest (CURRENT names it). Removes nothing: the damaged manifest and every segment
  // stay. Corruption if not even the header record survives.
  static Status repair(Env* env, const std::string& path, RepairReport* report);

  const std::string& path() const { return path_; }
  const StoreOptions& options() const { return options_; }
  StoreSummary summary() const;

  // --- reading the visible version ---
  // The visible version, pinned: it reads the same however many commits follow.
  std::shared_ptr<const Version> current() const { return current_; }
  const std::vector<TileKey>& tile_keys() const {
    return current_->tiles.keys();
  }  // sorted (t first)
  const std::set<int32_t>& frames() const {
    return current_->frames;
  }  // summary().frames, without file stats
  // The tiles of time cells [t_lo, t_hi] (TileKey::t), sorted: a binary search, not a scan.
  std::vector<TileKey> tile_keys_in_cells(int32_t t_lo, int32_t t_hi) const;
  // The tiles that may hold samples with time in [t0, t1] seconds, sorted.
  std::vector<TileKey> tile_keys_in_time(double t0, double t1) const;
  const TileMeta* tile_meta(const TileKey& key) const;
  // Reads and verifies one block (no cache), appending its samples: Corruption if the
  // segment is missing or short, or the block fails its checks.
  Status read_block(const BlockRef& block, std::vector<Hypersurfel>* out) const;
  // The pending transaction's checkpointed blocks (none without one).
  const std::vector<BlockRef>& pending_blocks() const;
  std::string segment_path(uint64_t id) const;
  std::string manifest_file() const { return manifest_path(manifest_id_); }
  // Reads a whole tile of the visible version (through the cache) and returns it pinned.
  Status read_tile(const TileKey& key, TileCache::Handle* out) const {
    return read_tile(*current_, key, out);
  }
  // The same for a version pinned earlier (current()).
  Status read_tile(const Version& version, const TileKey& key, TileCache::Handle* out) const;
  // The visible version's tile if the cache holds it whole, else an empty handle (no read).
  TileCache::Handle cached_tile(const TileKey& key) const;
  // One block through the cache, as an entry of its own (keyed as a tile of that block
  // alone): a time slice of a tile not cached whole reads only the blocks it meets.
  Status read_block_cached(const BlockRef& block, TileCache::Handle* out) const;
  // That block's entry if the cache holds it, else an empty handle (no read).
  TileCache::Handle cached_block(const BlockRef& block) const;
  TileCache& cache() const { return *cache_; }

  // --- writing (writer only) ---
  // A transaction as a handle: begin() opens one, commit() or abort() ends it, and one that
  // goes out of scope still open is aborted (its segments removed), so every error return
  // leaves the store at its last committed version. Ingest keeps a failed transaction
  // pending for --resume, so it uses begin_txn() and commit_txn() instead.
  class Txn {
   public:
    Txn() = default;
    Txn(Txn&& o) noexcept : store_(o.store_) { o.store_ = nullptr; }
    Txn& operator=(Txn&& o) noexcept;
    Txn(const Txn&) = delete;
    Txn& operator=(const Txn&) = delete;
    ~Txn() { end(); }
    bool is_open() const { return store_ != nullptr; }
    // Commits (Store::commit_txn); on failure the transaction stays open, to be aborted.
    Status commit();
    Status abort();

   private:
    friend class Store;
    explicit Txn(Store* store) : store_(store) {}
    void end();  // aborts if still open
    Store* store_ = nullptr;
  };
  // begin_txn() as a handle; the handle must not outlive the store.
  Status begin(const std::string& kind, const std::string& meta, Txn* out);
  const PendingTxn* pending_txn() const { return pending_ ? &pending_->info : nullptr; }
  // Starts a transaction. Busy if one is pending (resume or abort it first).
  Status begin_txn(const std::string& kind, const std::string& meta);
  // Appends an encoded block to the current segment; not durable until checkpoint().
  Status append_block(const EncodedBlock& block);
  // Makes everything appended so far durable, and records `frames` as done and the
  // JSON text `progress`. Still invisible to readers.
  Status checkpoint(const std::vector<int32_t>& frames, const std::string& progress);
  // Checkpoints, then makes the transaction's blocks visible. Atomic.
  Status commit_txn();
  // Forgets the pending transaction; its segments are removed.
  Status abort_txn();
  // At commit, tile `key` consists only of the blocks this transaction wrote for it (an
  // edit rewrites whole tiles: its old blocks are dropped).
  Status replace_tile(const TileKey& key);
  // Reserves n new sample ids (kIdMadeByEdit | counter) for pasted or cloned samples:
  // *first, *first + 1, ... The counter advances with the transaction, so a killed or
  // aborted edit gives the same ids again when it is rerun.
  Status allocate_ids(uint64_t n, uint64_t* first);
  // At commit, the store's named selections become `selections`.
  Status set_selections(const std::map<std::string, SelectionInfo>& selections);
  const std::map<std::string, SelectionInfo>& selections() const { return current_->selections; }
  // Edited objects (Hypersurfel::object): by id, the map from an object's place back to
  // where it was captured (a 4x4 affine; all zeros: pasted from another store). Id 0 is
  // the captured scene itself (identity). add_object() appends one at commit.
  const std::vector<Eigen::Matrix4d>& objects() const;
  Status add_object(const Eigen::Matrix4d& to_capture, uint32_t* id);
  // At commit, the capture rig the store records becomes `cameras` (ingest sets it).
  Status set_rig(const std::vector<Camera>& cameras);
  // The capture cameras recorded at ingest (empty for stores made before format 3).
  const std::vector<Camera>& rig() const { return current_->rig; }
  // The note (JSON text) the next commit records with its version; kept for later commits
  // until changed.
  void set_commit_note(const std::string& note);

  // --- versions ---
  // Every committed version, oldest first (a store's first commit is version 1).
  const std::vector<StoreVersion>& history() const { return history_; }
  uint64_t version() const { return history_.empty() ? 0 : history_.back().version; }
  // The store's identity (16 hex digits), kept by copies; "" before a writer has opened it.
  const std::string& store_id() const { return store_id_; }
  uint64_t oldest_readable_version() const;
  // Version `n` as it was committed (n from oldest_readable_version() to version()).
  Status version_at(uint64_t n, Version* out) const;
  // In a transaction that has written nothing yet: at commit the store reads as version
  // `n` did (an undo that is itself a new version, so it can be undone in turn).
  Status revert_to(uint64_t n);
  // Drops every version older than the newest `keep` (keep >= 1) and removes the segments
  // only they used; the remaining versions read exactly as before. Writer, no pending txn.
  // dry_run: only reports what it would drop and free (any mode; nothing is written).
  Status compact(uint64_t keep, CompactReport* report, bool dry_run = false);
  // A writer with no pending transaction becomes a reader of the version it committed
  // last, releasing the lock (a job's later steps read on without reopening).
  Status release_writer();

 private:
  Store(Env* env, std::string path, OpenMode mode, size_t cache_bytes);
  class Replay;  // store/src/manifest_replay.h
  Status load(RepairReport* salvage = nullptr);
  Status locate_manifest(RepairReport* salvage, uint64_t* mid) const;
  Status rewrite_manifest();
  Status append_record(const std::string& json);
  Status close_segment();
  Status remove_unreferenced_files();
  Status unreferenced_segments(std::set<uint64_t>* out) const;
  bool manifest_of_this_store(const std::string& file) const;
  bool is_debris_segment(uint64_t id) const;
  // Sealed segments of this store whose transaction the manifest never saw begin
  // (id, txn): evidence of records lost from the manifest's end; refuse_lost_records()
  // makes an open fail on them (Corruption) unless a repair named them orphans.
  Status lost_record_segments(std::vector<std::pair<uint64_t, uint64_t>>* out) const;
  Status refuse_lost_records() const;
  // The error for a segment a version names that is not there (`where`: file @offset).
  Status missing_segment(const std::string& where) const;
  void mark_readable();
  std::set<uint64_t> retained_segments() const;  // named by any readable version or the pending txn
  static Status check_no_store_files(Env* env, const std::string& path);
  // open(), keeping a reader's history when `keep_history` (open_version rebuilds from it).
  static Status open_keeping(Env* env, const std::string& path, OpenMode mode, size_t cache_bytes,
                             bool keep_history, std::unique_ptr<Store>* out);
  std::string manifest_path(uint64_t id) const;
  Status open_segment_for_read(uint64_t id, const RandomAccessFile** out) const;

  Env* env_;
  std::string path_;
  OpenMode mode_;
  StoreOptions options_;
  std::unique_ptr<FileLock> lock_;
  std::unique_ptr<TileCache> cache_;

  // Versions: base_ is the oldest readable one, log_ each later commit's edit, so any
  // version from base_ to the latest can be rebuilt; current_ is the one read.
  struct CommittedEdit {
    uint64_t txn = 0;
    uint64_t version = 0;
    VersionEdit edit;                 // without its blocks, which are held packed:
    std::vector<std::string> packed;  // packed block lists (store/src/block_list.h), in order
    std::set<uint64_t> segments;      // the segments its blocks live in
  };
  // A committed edit as log_ holds it: its blocks packed, reusing `packed` when those lists
  // hold exactly them (what the manifest's records or this writer's checkpoints said).
  static CommittedEdit committed(uint64_t txn, uint64_t version, VersionEdit edit,
                                 std::vector<std::string> packed);
  // The edit with its blocks again.
  static Status unpacked(const CommittedEdit& c, VersionEdit* out);
  Version base_;
  std::vector<CommittedEdit> log_;
  // A reader reads current_ only, so it drops what rebuilding another version needs: base_'s
  // tiles (after hv compact a second copy of the index) and log_'s edits and packed lists,
  // keeping the segments they name. version_at then refuses.
  void release_history();
  bool history_released_ = false;
  std::set<uint64_t> base_segments_;  // base_.segments() once released
  std::shared_ptr<const Version> current_ = std::make_shared<Version>();
  std::vector<StoreVersion> history_;
  std::set<uint64_t> dead_segments_;  // compact: named in the manifest until removed
  std::set<uint64_t> orphans_;        // repair: segments whose records were lost, kept unread

  // The pending transaction, all of it: one reset() forgets it (commit, abort).
  struct Pending {
    PendingTxn info;
    VersionEdit edit;                 // checkpointed so far
    VersionEdit unsynced;             // added since the last checkpoint
    std::vector<std::string> packed;  // the checkpoints' block lists
    std::set<uint64_t> segments;      // the segments it wrote
  };
  std::unique_ptr<Pending> pending_;
  std::string commit_note_;
  uint64_t pending_next_id() const;

  std::string store_id_;
  int format_read_ =
      kStoreFormatVersion;  // of the manifest replayed (a writer rewrites it current)
  uint64_t torn_offset_ = 0;
  uint64_t torn_bytes_ = 0;

  uint64_t next_segment_ = 1;
  uint64_t next_txn_ = 1;
  uint64_t manifest_id_ = 0;
  uint64_t replayed_manifest_id_ = 0;  // the manifest load() read
  std::unique_ptr<WritableFile> manifest_;
  std::unique_ptr<WritableFile> segment_;
  uint64_t segment_id_ = 0;
  uint64_t segment_size_ = 0;
  Status sticky_error_;  // first write failure; every later write returns it

  mutable std::mutex files_mu_;
  mutable std::map<uint64_t, std::unique_ptr<RandomAccessFile>> open_segments_;
};

}  // namespace hv
