#pragma once
// Version and VersionEdit: the store's state at one commit, and what one transaction
// changes (after LevelDB's Version / VersionEdit). A Version is immutable once the store
// publishes it: readers hold a std::shared_ptr<const Version> and keep reading it while
// the writer commits newer ones. A VersionEdit is the typed record of one transaction:
// the manifest's checkpoint records are its pieces, replay at open and commit both apply
// it with apply_edit(), and rewriting the manifest writes the same record back.
// docs/format/store.md, "Versions".

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "store/model/camera.h"
#include "store/model/grid.h"
#include "store/tile_blocks.h"

namespace hv {

struct TileMeta {
  TileBlocks blocks;
  uint64_t count = 0;
  uint64_t bytes = 0;
  Bounds4 bounds;
  uint32_t selection_bits =
      0;                 // OR of its blocks': a tile without a selection's bit holds none of it
  uint64_t content = 0;  // a hash of the block list: the tile cache's key beside the TileKey
};

// A named selection (paper Sect. 4): one bit of Hypersurfel::selection, with the number
// of samples that have it set.
struct SelectionInfo {
  int bit = 0;
  uint64_t count = 0;
};

// The tiles of a version in key order (t first): their keys and their entries as two
// arrays side by side, found by binary search. An open store holds an entry a tile of
// its whole sequence; a hash map beside a sorted key list took 152 bytes a tile (a
// 128-byte node, its bucket, the key again), these take 96 (docs/PERFORMANCE.md, "The
// index's memory").
class TileIndex {
 public:
  size_t size() const { return keys_.size(); }
  const std::vector<TileKey>& keys() const { return keys_; }
  const TileKey& key(size_t i) const { return keys_[i]; }
  const TileMeta& meta(size_t i) const { return metas_[i]; }
  // The entry's place, or size() when there is none.
  size_t index_of(const TileKey& key) const;
  const TileMeta* find(const TileKey& key) const {
    const size_t i = index_of(key);
    return i == size() ? nullptr : &metas_[i];
  }
  TileMeta* find(const TileKey& key) {
    const size_t i = index_of(key);
    return i == size() ? nullptr : &metas_[i];
  }

  // Removes these keys' entries.
  void erase(const std::set<TileKey>& keys);
  // Adds entries for keys it does not hold, `fresh` sorted by key: appended when they
  // all follow its last key (a writer going on in time), else merged in.
  void insert(std::vector<std::pair<TileKey, TileMeta>>&& fresh);
  void shrink_to_fit();

 private:
  std::vector<TileKey> keys_;
  std::vector<TileMeta> metas_;
};

struct Version {
  uint64_t number = 0;  // 0: the empty store before its first commit
  TileIndex tiles;
  std::set<int32_t> frames;
  std::map<std::string, SelectionInfo> selections;
  std::vector<Camera> rig;
  // Edited objects (Hypersurfel::object): the map from an object's place back to where it
  // was captured; object 0 is the captured scene (identity), all zeros: pasted from elsewhere.
  std::vector<Eigen::Matrix4d> objects{Eigen::Matrix4d::Identity()};
  uint64_t next_id = 1;  // counter of sample ids made by edits

  const TileMeta* tile(const TileKey& key) const { return tiles.find(key); }
  // The segments its blocks live in.
  std::set<uint64_t> segments() const;
};

struct VersionEdit {
  bool reset = false;            // the edit starts from an empty version (a snapshot, a revert)
  std::vector<BlockRef> blocks;  // new blocks, appended to their tiles
  std::set<TileKey> replaced;    // tiles whose old blocks go (an edit rewrites whole tiles)
  std::set<int32_t> frames;      // frames the version gains
  // Values the version takes, when set.
  std::optional<std::map<std::string, SelectionInfo>> selections;
  std::optional<std::vector<Camera>> rig;
  std::optional<std::vector<Eigen::Matrix4d>> objects;
  uint64_t next_id = 0;  // 0: unchanged
  // A revert: the edit is the snapshot of this earlier version, and the manifest records
  // just its number while that version stays readable (0: not a revert).
  uint64_t revert_to = 0;

  bool empty() const {
    return !reset && blocks.empty() && replaced.empty() && frames.empty() && !selections && !rig &&
           !objects && next_id == 0;
  }
  // Appends a later piece of the same transaction (checkpoints accumulate).
  void merge(const VersionEdit& later);
};

// Applies `edit` to `v` in place: replaced tiles lose their blocks, new blocks join
// their tiles in (segment, offset) order, values are taken.
void apply_edit(const VersionEdit& edit, Version* v);
// The edit that turns an empty store into `v` (the manifest's snapshot, a revert).
VersionEdit snapshot_of(const Version& v);

}  // namespace hv
