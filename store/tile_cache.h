#pragma once
// TileCache: an LRU cache of decoded tiles charged in bytes (after LevelDB's Cache).
// A lookup or insert returns a Handle that pins the entry; pinned entries are never
// evicted, and total charge may exceed the capacity only by what is pinned.
// Thread-safety: all methods are safe to call concurrently (one mutex).

#include <cstddef>
#include <list>
#include <memory>
#include <mutex>
#include <unordered_map>
#include <vector>

#include "store/model/grid.h"
#include "store/model/hypersurfel.h"

namespace hv {

struct Tile {
  TileKey key;
  uint64_t content = 0;  // which version of the tile (TileMeta::content): part of the cache key
  std::vector<Hypersurfel> surfels;
  // Where each run of samples with the same t begins, then surfels.size(): writers lay a
  // tile out a frame at a time, so a time slice visits only its frames' runs. Empty:
  // not indexed (scan every sample).
  std::vector<uint32_t> time_runs;
  size_t charge() const {
    return sizeof(Tile) + surfels.capacity() * sizeof(Hypersurfel) +
           time_runs.capacity() * sizeof(uint32_t);
  }
  // Fills time_runs from surfels (t compared bit for bit, so NaN times end a run).
  void index_time_runs();
};

class TileCache {
 public:
  // A pinned reference to a cached tile. Move-only; unpins on destruction.
  class Handle {
   public:
    Handle() = default;
    Handle(Handle&& o) noexcept : cache_(o.cache_), entry_(o.entry_) { o.cache_ = nullptr; }
    Handle& operator=(Handle&& o) noexcept;
    Handle(const Handle&) = delete;
    Handle& operator=(const Handle&) = delete;
    ~Handle() { reset(); }
    void reset();
    explicit operator bool() const { return cache_ != nullptr; }
    const Tile& tile() const;

   private:
    friend class TileCache;
    Handle(TileCache* c, void* e) : cache_(c), entry_(e) {}
    TileCache* cache_ = nullptr;
    void* entry_ = nullptr;
  };

  explicit TileCache(size_t capacity_bytes) : capacity_(capacity_bytes) {}
  ~TileCache();
  TileCache(const TileCache&) = delete;
  TileCache& operator=(const TileCache&) = delete;

  // Entries are keyed by tile and content: readers of two store versions share an entry
  // only where the tile is the same in both.
  Handle lookup(const TileKey& key, uint64_t content = 0);
  // Inserts (replacing any entry with the same key and content) and returns it pinned.
  Handle insert(std::shared_ptr<const Tile> tile);
  void erase(const TileKey& key, uint64_t content = 0);  // drops the entry once no handle pins it

  size_t capacity() const { return capacity_; }
  size_t usage() const;         // bytes charged, pinned included
  size_t pinned_usage() const;  // bytes charged by pinned entries
  size_t hits() const;
  size_t misses() const;

 private:
  struct Entry {
    std::shared_ptr<const Tile> tile;
    size_t charge = 0;
    int pins = 0;
    bool in_cache = true;
    std::list<Entry*>::iterator lru_pos;  // valid when pins == 0 && in_cache
  };
  void unpin(Entry* e);
  void evict_locked();
  void drop_locked(Entry* e);

  struct Key {
    TileKey tile;
    uint64_t content = 0;
    bool operator==(const Key& o) const { return tile == o.tile && content == o.content; }
  };
  struct KeyHash {
    size_t operator()(const Key& k) const {
      return TileKeyHash()(k.tile) ^ (k.content * 0x9e3779b97f4a7c15ull);
    }
  };
  const size_t capacity_;
  mutable std::mutex mu_;
  std::unordered_map<Key, Entry*, KeyHash> table_;
  std::list<Entry*> lru_;  // unpinned entries, least recently used first
  size_t usage_ = 0;
  size_t pinned_ = 0;
  size_t hits_ = 0, misses_ = 0;
};

}  // namespace hv
