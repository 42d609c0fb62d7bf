// Version and VersionEdit (store/version.h): applying one transaction's record.
#include "store/version.h"

#include <algorithm>
#include <map>
#include <vector>

namespace hv {
namespace {

template <class B>
bool block_order(const B& a, const B& b) {
  return a.segment != b.segment ? a.segment < b.segment : a.offset < b.offset;
}

}  // namespace

size_t TileIndex::index_of(const TileKey& key) const {
  const auto it = std::lower_bound(keys_.begin(), keys_.end(), key);
  return it != keys_.end() && *it == key ? static_cast<size_t>(it - keys_.begin()) : size();
}

void TileIndex::erase(const std::set<TileKey>& gone) {
  // Most edits replace no tile: found by search first, so they cost nothing here.
  size_t first = size();
  for (const TileKey& k : gone) first = std::min(first, index_of(k));
  if (first == size()) return;
  size_t out = first;
  for (size_t i = first; i < keys_.size(); ++i) {
    if (gone.count(keys_[i])) continue;
    if (out != i) {
      keys_[out] = keys_[i];
      metas_[out] = std::move(metas_[i]);
    }
    ++out;
  }
  keys_.resize(out);
  metas_.resize(out);
}

void TileIndex::insert(std::vector<std::pair<TileKey, TileMeta>>&& fresh) {
  if (fresh.empty()) return;
  if (keys_.empty() || keys_.back() < fresh.front().first) {
    for (auto& [k, m] : fresh) {
      keys_.push_back(k);
      metas_.push_back(std::move(m));
    }
    return;
  }
  std::vector<TileKey> keys;
  std::vector<TileMeta> metas;
  keys.reserve(keys_.size() + fresh.size());
  metas.reserve(keys_.size() + fresh.size());
  size_t i = 0, j = 0;
  while (i < keys_.size() || j < fresh.size()) {
    if (j == fresh.size() || (i < keys_.size() && keys_[i] < fresh[j].first)) {
      keys.push_back(keys_[i]);
      metas.push_back(std::move(metas_[i++]));
    } else {
      keys.push_back(fresh[j].first);
      metas.push_back(std::move(fresh[j++].second));
    }
  }
  keys_ = std::move(keys);
  metas_ = std::move(metas);
}

void TileIndex::shrink_to_fit() {
  keys_.shrink_to_fit();
  metas_.shrink_to_fit();
}

std::set<uint64_t> Version::segments() const {
  std::set<uint64_t> s;
  uint64_t last = ~uint64_t{0};  // a tile's blocks are in segment order, most in one
  for (size_t i = 0; i < tiles.size(); ++i) {
    for (const TileBlock& b : tiles.meta(i).blocks) {
      if (b.segment != last) s.insert(b.segment);
      last = b.segment;
    }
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
  // The index is kept in key order in place: replaying a long manifest log rebuilt and
  // sorted every key at each transaction, quadratic in the sequence (10,000 frames opened
  // in 5 s: docs/PERFORMANCE.md, "Opening a long store").
  v->tiles.erase(e.replaced);
  std::map<TileKey, std::vector<TileBlock>> added;  // by tile: its list is coded anew once
  for (const BlockRef& b : e.blocks) added[b.key].push_back(TileBlock::of(b));
  std::vector<std::pair<TileKey, TileMeta>> fresh;
  for (auto& [k, more] : added) {
    TileMeta* m = v->tiles.find(k);
    if (!m) {
      fresh.emplace_back(k, TileMeta{});
      m = &fresh.back().second;
    }
    std::vector<TileBlock> blocks = m->blocks.to_vector();
    for (const TileBlock& b : more) {
      m->count += b.count;
      m->bytes += b.size;
      m->bounds.extend(b.bounds);
      m->selection_bits |= b.selection_bits;
      blocks.push_back(b);
    }
    std::sort(blocks.begin(), blocks.end(), block_order<TileBlock>);
    m->blocks = TileBlocks(blocks);
    m->content = content_hash(m->blocks);
  }
  v->tiles.insert(std::move(fresh));
  v->frames.insert(e.frames.begin(), e.frames.end());
  if (e.selections) v->selections = *e.selections;
  if (e.rig) v->rig = *e.rig;
  if (e.objects) v->objects = *e.objects;
  // Ids only ever grow, a revert included: an id is never given to two samples.
  v->next_id = std::max({next_id, v->next_id, e.next_id});
}

VersionEdit snapshot_of(const Version& v) {
  VersionEdit e;
  e.reset = true;
  for (size_t i = 0; i < v.tiles.size(); ++i) {
    for (const TileBlock& b : v.tiles.meta(i).blocks) e.blocks.push_back(b.ref(v.tiles.key(i)));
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
