#pragma once
// Where a tile's blocks live: BlockRef (one block, as edits and the manifest name it),
// TileBlock (the same without the tile's key) and TileBlocks (a tile's list of them as
// an open store's index holds it: coded, exact, about a third of a TileBlock's bytes).
// docs/PERFORMANCE.md, "The index's memory".

#include <cstddef>
#include <cstdint>
#include <iterator>
#include <memory>
#include <vector>

#include "store/base/hash.h"
#include "store/model/grid.h"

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

// A block of a known tile: a BlockRef without the key and with a 32-bit segment number
// (Store refuses to make segment 2^32).
struct TileBlock {
  uint64_t offset = 0;
  uint32_t segment = 0;
  uint32_t size = 0;
  uint32_t count = 0;
  uint32_t selection_bits = ~uint32_t{0};
  Bounds4 bounds;
  static TileBlock of(const BlockRef& b) {
    return TileBlock{b.offset, static_cast<uint32_t>(b.segment), b.size, b.count, b.selection_bits,
                     b.bounds};
  }
  BlockRef ref(const TileKey& key) const {
    return BlockRef{key, segment, offset, size, count, bounds, selection_bits};
  }
};
static_assert(sizeof(TileBlock) == 56);

// A tile's blocks in (segment, offset) order, held as one array of variable-length
// integers: each field as its difference from the block before (offsets from where
// that block ends, bounds as the difference of their float bits, time by a second-order
// prediction), so every value comes back bit for bit. Read by iterating; changed only
// by making a new list. 16 bytes and about 30 bytes a block on ingested footage,
// against 56 a block held as TileBlocks.
class TileBlocks {
 public:
  class iterator {
   public:
    using iterator_category = std::input_iterator_tag;
    using value_type = TileBlock;
    using difference_type = std::ptrdiff_t;
    using pointer = const TileBlock*;
    using reference = const TileBlock&;

    const TileBlock& operator*() const { return cur_; }
    const TileBlock* operator->() const { return &cur_; }
    iterator& operator++();
    bool operator==(const iterator& o) const { return i_ == o.i_; }
    bool operator!=(const iterator& o) const { return i_ != o.i_; }

   private:
    friend class TileBlocks;
    iterator(const uint8_t* p, uint32_t i, uint32_t n);
    void decode();

    const uint8_t* p_ = nullptr;
    uint32_t i_ = 0, n_ = 0;
    TileBlock cur_;
    TileBlock prev_;       // the block before cur_ (all zero before the first)
    uint32_t prev_t_ = 0;  // the float bits of the time bound before prev_'s
  };

  TileBlocks() = default;
  explicit TileBlocks(const std::vector<TileBlock>& blocks);  // in the order given
  TileBlocks(const TileBlocks& o);
  TileBlocks& operator=(const TileBlocks& o);
  TileBlocks(TileBlocks&& o) noexcept = default;
  TileBlocks& operator=(TileBlocks&& o) noexcept = default;

  size_t size() const { return n_; }
  bool empty() const { return n_ == 0; }
  iterator begin() const { return iterator(data_.get(), 0, n_); }
  iterator end() const { return iterator(nullptr, n_, n_); }
  std::vector<TileBlock> to_vector() const;
  size_t coded_bytes() const { return bytes_; }

 private:
  std::unique_ptr<uint8_t[]> data_;
  uint32_t bytes_ = 0;
  uint32_t n_ = 0;
};
static_assert(sizeof(TileBlocks) == 16);

// FNV-1a over the blocks' (segment, offset): a tile's cache key beside its TileKey. Two
// versions of a tile share a cache entry only when they consist of the same blocks
// (segments are immutable, so the same bytes); one block alone is keyed as a tile of it.
template <class Blocks>
uint64_t content_hash(const Blocks& blocks) {
  Fnv1a h;
  for (const TileBlock& b : blocks) h.u64(b.segment).u64(b.offset);
  return h.value();
}

}  // namespace hv
