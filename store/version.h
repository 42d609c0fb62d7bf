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
#include <unordered_map>
#include <vector>

#include "store/camera.h"
#include "store/grid.h"

namespace hv {

// Where one block of a tile lives. A tile's surfels are its blocks concatenated in
// (segment, offset) order.
struct BlockRef {
  TileKey key;
  uint64_t segment = 0;
  uint64_t offset = 0;
  uint32_t size = 0;
  uint32_t count = 0;
  Bounds4 bounds;
  uint32_t selection_bits = ~uint32_t{0};  // OR of its samples' selection bits (all: unknown)
};

// A block as a tile's index holds it: a BlockRef without the key (the tile's own) and
// with a 32-bit segment number (Store refuses to make segment 2^32), 56 bytes against
// 80, for the index an open store keeps of every block (docs/PERFORMANCE.md, "The
// index's memory").
struct TileBlock {
  uint64_t offset = 0;
  uint32_t segment = 0;
  uint32_t size = 0;
  uint32_t count = 0;
  uint32_t selection_bits = ~uint32_t{0};
  Bounds4 bounds;
  static TileBlock of(const BlockRef& b) {
    return TileBlock{b.offset, static_cast<uint32_t>(b.segment), b.size, b.count, b.selection_bits, b.bounds};
  }
  BlockRef ref(const TileKey& key) const { return BlockRef{key, segment, offset, size, count, bounds, selection_bits}; }
};
static_assert(sizeof(TileBlock) == 56);

// FNV-1a over the blocks' (segment, offset): a tile's cache key beside its TileKey. Two
// versions of a tile share a cache entry only when they consist of the same blocks
// (segments are immutable, so the same bytes); one block alone is keyed as a tile of it.
uint64_t content_hash(const std::vector<TileBlock>& blocks);

struct TileMeta {
  std::vector<TileBlock> blocks;
  uint64_t count = 0;
  uint64_t bytes = 0;
  Bounds4 bounds;
  uint32_t selection_bits = 0;  // OR of its blocks': a tile without a selection's bit holds none of it
  uint64_t content = 0;         // a hash of the block list: the tile cache's key beside the TileKey
};

// A named selection (paper Sect. 4): one bit of Hypersurfel::selection, with the number
// of samples that have it set.
struct SelectionInfo {
  int bit = 0;
  uint64_t count = 0;
};

struct Version {
  uint64_t number = 0;  // 0: the empty store before its first commit
  std::unordered_map<TileKey, TileMeta, TileKeyHash> tiles;
  std::vector<TileKey> sorted_keys;  // tiles' keys, sorted (t first)
  std::set<int32_t> frames;
  std::map<std::string, SelectionInfo> selections;
  std::vector<Camera> rig;
  // Edited objects (Hypersurfel::object): the map from an object's place back to where it
  // was captured; object 0 is the captured scene (identity), all zeros: pasted from elsewhere.
  std::vector<Eigen::Matrix4d> objects{Eigen::Matrix4d::Identity()};
  uint64_t next_id = 1;  // counter of sample ids made by edits

  const TileMeta* tile(const TileKey& key) const {
    auto it = tiles.find(key);
    return it == tiles.end() ? nullptr : &it->second;
  }
  // The segments its blocks live in.
  std::set<uint64_t> segments() const;
};

struct VersionEdit {
  bool reset = false;  // the edit starts from an empty version (a snapshot, a revert)
  std::vector<BlockRef> blocks;   // new blocks, appended to their tiles
  std::set<TileKey> replaced;     // tiles whose old blocks go (an edit rewrites whole tiles)
  std::set<int32_t> frames;       // frames the version gains
  // Values the version takes, when set.
  std::optional<std::map<std::string, SelectionInfo>> selections;
  std::optional<std::vector<Camera>> rig;
  std::optional<std::vector<Eigen::Matrix4d>> objects;
  uint64_t next_id = 0;  // 0: unchanged
  // A revert: the edit is the snapshot of this earlier version, and the manifest records
  // just its number while that version stays readable (0: not a revert).
  uint64_t revert_to = 0;

  bool empty() const {
    return !reset && blocks.empty() && replaced.empty() && frames.empty() && !selections && !rig && !objects &&
           next_id == 0;
  }
  // Appends a later piece of the same transaction (checkpoints accumulate).
  void merge(const VersionEdit& later);
};

// Applies `edit` to `v` in place: replaced tiles lose their blocks, new blocks join
// their tiles in (segment, offset) order, values are taken. Keeps sorted_keys current.
void apply_edit(const VersionEdit& edit, Version* v);
// The edit that turns an empty store into `v` (the manifest's snapshot, a revert).
VersionEdit snapshot_of(const Version& v);

}  // namespace hv
