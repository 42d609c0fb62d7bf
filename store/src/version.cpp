// Version and VersionEdit (store/version.h): applying one transaction's record.
#include "store/version.h"

#include <algorithm>
#include <vector>

namespace hv {
namespace {

template <class B>
bool block_order(const B& a, const B& b) {
  return a.segment != b.segment ? a.segment < b.segment : a.offset < b.offset;
}

}  // namespace

// FNV-1a over the block list: two versions of a tile share a cache entry only when they
// consist of the same blocks (segments are immutable, so the same bytes).
uint64_t content_hash(const std::vector<TileBlock>& blocks) {
  uint64_t h = 1469598103934665603ull;
  auto mix = [&](uint64_t x) {
    for (int i = 0; i < 8; ++i) {
      h ^= (x >> (8 * i)) & 0xff;
      h *= 1099511628211ull;
    }
  };
  for (const TileBlock& b : blocks) {
    mix(b.segment);
    mix(b.offset);
  }
  return h;
}

std::set<uint64_t> Version::segments() const {
  std::set<uint64_t> s;
  for (const auto& [k, m] : tiles) {
    for (const TileBlock& b : m.blocks) s.insert(b.segment);
  }
  return s;
}

void VersionEdit::merge(const VersionEdit& later) {
  if (later.reset) {
    *this = VersionEdit{};
    reset = true;
  }
  blocks.insert(blocks.end(), later.blocks.begin(), later.blocks.end());
  replaced.insert(later.replaced.begin(), later.replaced.end());
  frames.insert(later.frames.begin(), later.frames.end());
  if (later.selections) selections = later.selections;
  if (later.rig) rig = later.rig;
  if (later.objects) objects = later.objects;
  next_id = std::max(next_id, later.next_id);
  if (later.revert_to) revert_to = later.revert_to;
}

void apply_edit(const VersionEdit& e, Version* v) {
  const uint64_t next_id = v->next_id;
  if (e.reset) {
    const uint64_t number = v->number;
    *v = Version{};
    v->number = number;
  }
  // sorted_keys is kept current in place: replaying a long manifest log rebuilt and
  // sorted every key at each transaction, quadratic in the sequence (10,000 frames opened
  // in 5 s: docs/PERFORMANCE.md, "Opening a long store").
  bool erased = false;
  for (const TileKey& k : e.replaced) erased |= v->tiles.erase(k) > 0;
  if (erased && !e.reset) {
    std::vector<TileKey>& keys = v->sorted_keys;
    keys.erase(std::remove_if(keys.begin(), keys.end(), [&](const TileKey& k) { return e.replaced.count(k) > 0; }),
               keys.end());
  }
  std::vector<TileKey> fresh_keys;
  std::set<TileKey> touched;
  for (const BlockRef& b : e.blocks) {
    auto [it, fresh] = v->tiles.try_emplace(b.key);
    if (fresh) fresh_keys.push_back(b.key);
    TileMeta& m = it->second;
    m.blocks.push_back(TileBlock::of(b));
    m.count += b.count;
    m.bytes += b.size;
    m.bounds.extend(b.bounds);
    m.selection_bits |= b.selection_bits;
    touched.insert(b.key);
  }
  for (const TileKey& k : touched) {
    TileMeta& m = v->tiles[k];
    std::sort(m.blocks.begin(), m.blocks.end(), block_order<TileBlock>);
    m.content = content_hash(m.blocks);
  }
  v->frames.insert(e.frames.begin(), e.frames.end());
  if (e.selections) v->selections = *e.selections;
  if (e.rig) v->rig = *e.rig;
  if (e.objects) v->objects = *e.objects;
  // Ids only ever grow, a revert included: an id is never given to two samples.
  v->next_id = std::max({next_id, v->next_id, e.next_id});
  if (e.reset) {
    v->sorted_keys.clear();
    v->sorted_keys.reserve(v->tiles.size());
    for (const auto& [k, m] : v->tiles) v->sorted_keys.push_back(k);
    std::sort(v->sorted_keys.begin(), v->sorted_keys.end());
  } else if (!fresh_keys.empty()) {
    // New tiles: sorted, then appended (a writer going on in time) or merged in.
    std::sort(fresh_keys.begin(), fresh_keys.end());
    const size_t old = v->sorted_keys.size();
    v->sorted_keys.insert(v->sorted_keys.end(), fresh_keys.begin(), fresh_keys.end());
    if (old > 0 && fresh_keys.front() < v->sorted_keys[old - 1]) {
      std::inplace_merge(v->sorted_keys.begin(), v->sorted_keys.begin() + static_cast<std::ptrdiff_t>(old),
                         v->sorted_keys.end());
    }
  }
}

VersionEdit snapshot_of(const Version& v) {
  VersionEdit e;
  e.reset = true;
  for (const TileKey& k : v.sorted_keys) {
    const TileMeta& m = v.tiles.at(k);
    for (const TileBlock& b : m.blocks) e.blocks.push_back(b.ref(k));
  }
  std::sort(e.blocks.begin(), e.blocks.end(), block_order<BlockRef>);
  e.frames = v.frames;
  e.selections = v.selections;
  e.rig = v.rig;
  e.objects = v.objects;
  e.next_id = v.next_id;
  return e;
}

}  // namespace hv
