#include "ops/slice_reader.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace hv {
namespace {

// At least the samples a world time slice of `tiles` keeps (0 for any other slice): the
// counts of the blocks it meets, room reserved for them up front. Growing the output
// instead copied every sample about once more, faulted in twice the pages and held the
// old and the new array at once (the share of a tile's frames a slice spans, as this
// first was, runs short on frames fuller than the tile's mean: docs/PERFORMANCE.md,
// "Memory").
size_t expected_samples(const Store& store, const Hyperslice& slice, const std::vector<TileKey>& tiles) {
  return slice.is_world_time_slice() ? samples_in_blocks_met(store, slice, tiles) : 0;
}

// `tiles`: slice_candidate_tiles(store, slice).
template <class Fn>
Status for_each_in_slice(const Store& store, const Hyperslice& slice, const std::vector<TileKey>& tiles,
                         const TileFilter* keep_tile, SliceStats* stats, Fn&& fn, uint32_t selection_mask = 0) {
  SliceStats st;
  st.tiles_total = store.tile_keys().size();
  const bool in_time = slice.is_world_time_slice();
  auto visit = [&](const Tile& tile) {
    const std::vector<Hypersurfel>& surfels = tile.surfels;
    st.samples_scanned += surfels.size();
    const std::vector<uint32_t>& runs = tile.time_runs;
    if (in_time && !runs.empty()) {
      // contains_in_time() reads only t: one test a run of equal t (Tile::time_runs).
      for (size_t r = 0; r + 1 < runs.size(); ++r) {
        if (!slice.contains_in_time(surfels[runs[r]])) continue;
        st.samples_kept += runs[r + 1] - runs[r];
        for (uint32_t i = runs[r]; i < runs[r + 1]; ++i) fn(surfels[i]);
      }
    } else if (in_time) {
      for (const Hypersurfel& s : surfels) {
        if (!slice.contains_in_time(s)) continue;
        ++st.samples_kept;
        fn(s);
      }
    } else {
      for (const Hypersurfel& s : surfels) {
        if (!slice.contains(s)) continue;
        ++st.samples_kept;
        fn(s);
      }
    }
  };
  // What to read, in order: a tile whole (through the cache), or (a time slice of a
  // tile not cached whole) only the blocks it meets, since writers lay a tile out a block
  // a frame; each block is read and cached as an entry of its own. A tile's samples are
  // its blocks in order, so the samples come in the same order either way.
  struct Read {
    TileKey key;
    const TileMeta* meta;
    TileBlock block;
    bool whole;  // else `block` alone
    TileCache::Handle handle;
    Status status;
  };
  std::vector<Read> reads;
  for (const TileKey& k : tiles) {
    const TileMeta* meta = store.tile_meta(k);
    if (!slice.intersects(meta->bounds)) continue;  // tile culling by 4D bounds
    if (keep_tile && !(*keep_tile)(meta->bounds)) continue;
    if (selection_mask && !(meta->selection_bits & selection_mask)) continue;  // none of the selection
    ++st.tiles_read;
    // (A tile cached whole is found there again when it is read: read_tile looks first.)
    if (in_time && meta->blocks.size() > 1 && !store.cached_tile(k)) {
      for (const TileBlock& b : meta->blocks) {
        if (!slice.intersects(b.bounds)) continue;
        if (selection_mask && !(b.selection_bits & selection_mask)) continue;
        st.bytes_read += b.size;
        ++st.blocks_read;
        reads.push_back(Read{k, meta, b, false, {}, Status::ok()});
      }
      continue;
    }
    st.bytes_read += meta->bytes;
    st.blocks_read += meta->blocks.size();
    reads.push_back(Read{k, meta, TileBlock{}, true, {}, Status::ok()});
  }
  // Read and decoded in parallel, kSliceReadBatchBytes of samples at a time (or one tile,
  // if larger), then visited in order: the output does not depend on the thread count,
  // and an error is the first in order.
  for (size_t first = 0; first < reads.size();) {
    size_t last = first, bytes = 0;
    while (last < reads.size() && (last == first || bytes < kSliceReadBatchBytes)) {
      bytes += (reads[last].whole ? reads[last].meta->count : reads[last].block.count) * sizeof(Hypersurfel);
      ++last;
    }
    tbb::parallel_for(first, last, [&](size_t i) {
      Read& r = reads[i];
      r.status = r.whole ? store.read_tile(r.key, &r.handle) : store.read_block_cached(r.block.ref(r.key), &r.handle);
    });
    for (size_t i = first; i < last; ++i) {
      HV_RETURN_IF_ERROR(reads[i].status);
      visit(reads[i].handle.tile());
      reads[i].handle = TileCache::Handle();  // unpinned as soon as it is read
    }
    first = last;
  }
  if (stats) stats->add(st);
  return Status::ok();
}

}  // namespace

uint64_t samples_in_blocks_met(const Store& store, const Hyperslice& slice, const std::vector<TileKey>& tiles,
                               uint64_t* largest_tile) {
  uint64_t samples = 0, largest = 0;
  for (const TileKey& k : tiles) {
    const TileMeta* meta = store.tile_meta(k);
    if (!slice.intersects(meta->bounds)) continue;
    largest = std::max<uint64_t>(largest, meta->count);
    for (const TileBlock& b : meta->blocks) {
      if (slice.intersects(b.bounds)) samples += b.count;
    }
  }
  if (largest_tile) *largest_tile = largest;
  return samples;
}

std::vector<TileKey> slice_candidate_tiles(const Store& store, const Hyperslice& slice) {
  double t0, t1;
  if (!slice.time_bounds(&t0, &t1)) return store.tile_keys();
  // A quarter frame of margin against rounding; it never moves a frame's own time
  // (f / fps) into another frame.
  const double margin = 0.25 / store.options().grid.fps;
  return store.tile_keys_in_time(t0 - margin, t1 + margin);
}

void SliceStats::add(const SliceStats& o) {
  tiles_total += o.tiles_total;
  tiles_read += o.tiles_read;
  samples_scanned += o.samples_scanned;
  samples_kept += o.samples_kept;
  bytes_read += o.bytes_read;
  blocks_read += o.blocks_read;
}

Status read_slice_surfels(const Store& store, const Hyperslice& slice, std::vector<Hypersurfel>* out,
                          SliceStats* stats) {
  const std::vector<TileKey> tiles = slice_candidate_tiles(store, slice);
  out->reserve(out->size() + expected_samples(store, slice, tiles));
  return for_each_in_slice(store, slice, tiles, nullptr, stats, [&](const Hypersurfel& s) { out->push_back(s); });
}

Status read_slice_surfels(const Store& store, const Hyperslice& slice, const TileFilter& keep_tile,
                          std::vector<Hypersurfel>* out, SliceStats* stats) {
  const std::vector<TileKey> tiles = slice_candidate_tiles(store, slice);
  return for_each_in_slice(store, slice, tiles, &keep_tile, stats, [&](const Hypersurfel& s) { out->push_back(s); });
}

Status read_slice(const Store& store, const Hyperslice& slice, uint32_t selection_mask,
                  std::vector<SliceSample>* out, SliceStats* stats) {
  const double dt = 1.0 / store.options().grid.fps;
  const bool in_time = slice.is_world_time_slice();
  const std::vector<TileKey> tiles = slice_candidate_tiles(store, slice);
  if (selection_mask == 0) out->reserve(out->size() + expected_samples(store, slice, tiles));
  return for_each_in_slice(store, slice, tiles, nullptr, stats, [&](const Hypersurfel& s) {
    if (selection_mask != 0 && (s.selection & selection_mask) == 0) return;
    out->emplace_back();
    if (in_time) {
      slice.project_in_time(s, &out->back());
    } else {
      slice.project(s, dt, &out->back());
    }
  }, selection_mask);
}

}  // namespace hv
