#pragma once
// Reading a hyperslice out of the tile store: only tiles whose 4D bounds meet the slab
// are read (through the store's byte-charged cache), and only samples satisfying Eq. (3)
// are kept. Samples come out in tile-key order, then stored order: deterministic.
// Thread-safe (the store's readers are).

#include <cstdint>
#include <functional>
#include <vector>

#include "ops/slice.h"
#include "store/store.h"

namespace hv {

// A slice's tiles and blocks are read and decoded in parallel, this many bytes of decoded
// samples at a time (or one tile, if larger), pinned in the cache until visited: what a
// reader holds beside its output (the job runner's memory estimate counts it).
constexpr size_t kSliceReadBatchBytes = size_t{4} << 20;

struct SliceStats {
  uint64_t tiles_total = 0;  // the store's
  uint64_t tiles_read = 0;   // after culling by bounds
  uint64_t samples_scanned = 0;
  uint64_t samples_kept = 0;  // appended to the output (inside the slice, and selected)
  uint64_t bytes_read = 0;    // compressed bytes of the tiles read (of their blocks read)
  uint64_t blocks_read = 0;   // a time slice of a tile not cached whole reads only its blocks
  void add(const SliceStats& o);
};

// The store's tiles a slice may meet, sorted: for a time slice only those of its time
// cells (found by binary search, so a frame of a long sequence costs no scan of every
// tile), else all of them.
std::vector<TileKey> slice_candidate_tiles(const Store& store, const Hyperslice& slice);

// The samples of the blocks a slice meets among `tiles` (slice_candidate_tiles): an
// upper bound of what it keeps, from the block index alone. With `largest_tile`, also the
// sample count of the largest tile it meets.
uint64_t samples_in_blocks_met(const Store& store, const Hyperslice& slice,
                               const std::vector<TileKey>& tiles, uint64_t* largest_tile = nullptr);

// The raw hypersurfels of the slice (unprojected), appended to *out.
Status read_slice_surfels(const Store& store, const Hyperslice& slice,
                          std::vector<Hypersurfel>* out, SliceStats* stats);
// The same, reading only the tiles whose bounds `keep_tile` also accepts (e.g. a region's
// culling, Region::may_touch).
using TileFilter = std::function<bool(const Bounds4&)>;
Status read_slice_surfels(const Store& store, const Hyperslice& slice, const TileFilter& keep_tile,
                          std::vector<Hypersurfel>* out, SliceStats* stats);
// The slice projected to 3D splats (p' = P R p, V' = P R V R^T P^T), appended to *out.
// selection_mask != 0 keeps only samples with (selection & mask) != 0.
Status read_slice(const Store& store, const Hyperslice& slice, uint32_t selection_mask,
                  std::vector<SliceSample>* out, SliceStats* stats);

}  // namespace hv
