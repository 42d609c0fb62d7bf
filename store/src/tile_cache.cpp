// TileCache: byte-charged LRU with pinning (after LevelDB util/cache.cc).
#include "store/tile_cache.h"

#include <cstring>

namespace hv {

void Tile::index_time_runs() {
  time_runs.clear();
  uint32_t prev = 0;
  for (size_t i = 0; i < surfels.size(); ++i) {
    uint32_t t;
    std::memcpy(&t, &surfels[i].t, 4);
    if (i == 0 || t != prev) time_runs.push_back(static_cast<uint32_t>(i));
    prev = t;
  }
  time_runs.push_back(static_cast<uint32_t>(surfels.size()));
  time_runs.shrink_to_fit();
}

TileCache::Handle& TileCache::Handle::operator=(Handle&& o) noexcept {
  if (this != &o) {
    reset();
    cache_ = o.cache_;
    entry_ = o.entry_;
    o.cache_ = nullptr;
  }
  return *this;
}

void TileCache::Handle::reset() {
  if (cache_) cache_->unpin(static_cast<Entry*>(entry_));
  cache_ = nullptr;
  entry_ = nullptr;
}

const Tile& TileCache::Handle::tile() const { return *static_cast<Entry*>(entry_)->tile; }

TileCache::~TileCache() {
  for (auto& [k, e] : table_) delete e;
}

TileCache::Handle TileCache::lookup(const TileKey& key, uint64_t content) {
  std::lock_guard<std::mutex> l(mu_);
  auto it = table_.find(Key{key, content});
  if (it == table_.end()) {
    ++misses_;
    return Handle();
  }
  ++hits_;
  Entry* e = it->second;
  if (e->pins++ == 0) {
    lru_.erase(e->lru_pos);
    pinned_ += e->charge;
  }
  return Handle(this, e);
}

TileCache::Handle TileCache::insert(std::shared_ptr<const Tile> tile) {
  std::lock_guard<std::mutex> l(mu_);
  auto* e = new Entry;
  e->charge = tile->charge();
  e->tile = std::move(tile);
  e->pins = 1;
  const Key key{e->tile->key, e->tile->content};
  auto it = table_.find(key);
  if (it != table_.end()) {
    Entry* old = it->second;
    old->in_cache = false;
    if (old->pins == 0) {
      lru_.erase(old->lru_pos);
      drop_locked(old);
    }
    table_.erase(it);
  }
  table_[key] = e;
  usage_ += e->charge;
  pinned_ += e->charge;
  evict_locked();
  return Handle(this, e);
}

void TileCache::erase(const TileKey& key, uint64_t content) {
  std::lock_guard<std::mutex> l(mu_);
  auto it = table_.find(Key{key, content});
  if (it == table_.end()) return;
  Entry* e = it->second;
  table_.erase(it);
  e->in_cache = false;
  if (e->pins == 0) {
    lru_.erase(e->lru_pos);
    drop_locked(e);
  }
}

void TileCache::unpin(Entry* e) {
  std::lock_guard<std::mutex> l(mu_);
  if (--e->pins > 0) return;
  pinned_ -= e->charge;
  if (!e->in_cache) {
    drop_locked(e);
    return;
  }
  e->lru_pos = lru_.insert(lru_.end(), e);
  evict_locked();
}

void TileCache::drop_locked(Entry* e) {
  usage_ -= e->charge;
  delete e;
}

void TileCache::evict_locked() {
  while (usage_ > capacity_ && !lru_.empty()) {
    Entry* victim = lru_.front();
    lru_.pop_front();
    table_.erase(Key{victim->tile->key, victim->tile->content});
    drop_locked(victim);
  }
}

size_t TileCache::usage() const {
  std::lock_guard<std::mutex> l(mu_);
  return usage_;
}
size_t TileCache::pinned_usage() const {
  std::lock_guard<std::mutex> l(mu_);
  return pinned_;
}
size_t TileCache::hits() const {
  std::lock_guard<std::mutex> l(mu_);
  return hits_;
}
size_t TileCache::misses() const {
  std::lock_guard<std::mutex> l(mu_);
  return misses_;
}

}  // namespace hv
