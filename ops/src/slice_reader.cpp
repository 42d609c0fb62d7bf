#include "ops/slice_reader.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace hv {
namespace {

// The samples of a tile's blocks that meet the slice: an upper bound of what it keeps
// of the tile (a block is one frame of one tile for ingested footage).
uint64_t samples_in_blocks_met(const TileMeta& meta, const Hyperslice& slice) {
  uint64_t n = 0;
  for (const TileBlock& b : meta.blocks) n += slice.intersects(b.bounds) ? b.count : 0;
  return n;
}

// Calls fn(first, last) for each run [first, last) of a tile's samples that the slice
// keeps (`keep` tests each sample besides), in order.
template <class Keep, class Fn>
void for_each_kept_run(const Hyperslice& slice, bool in_time, const Tile& tile, const Keep& keep,
                       Fn&& fn) {
  const std::vector<Hypersurfel>& surfels = tile.surfels;
  const std::vector<uint32_t>& runs = tile.time_runs;
  auto each = [&](uint32_t b, uint32_t e, auto&& contains) {
    auto kept = [&](uint32_t i) { return contains(surfels[i]) && keep(surfels[i]); };
    for (uint32_t i = b; i < e;) {
      while (i < e && !kept(i)) ++i;
      if (i == e) break;
      uint32_t j = i + 1;
      while (j < e && kept(j)) ++j;
      fn(i, j);
      i = j;
    }
  };
  const uint32_t n = static_cast<uint32_t>(surfels.size());
  if (in_time && !runs.empty()) {
    // contains_in_time() reads only t: one test a run of equal t (Tile::time_runs).
    for (size_t r = 0; r + 1 < runs.size(); ++r) {
      if (slice.contains_in_time(surfels[runs[r]]))
        each(runs[r], runs[r + 1], [](const Hypersurfel&) { return true; });
    }
  } else if (in_time) {
    each(0, n, [&](const Hypersurfel& s) { return slice.contains_in_time(s); });
  } else {
    each(0, n, [&](const Hypersurfel& s) { return slice.contains(s); });
  }
}

// Appends to *out, for every sample of the slice among `tiles` (slice_candidate_tiles)
// that `keep` accepts, emit(sample, &entry), in tile order and then stored order.
// Tiles and blocks are read and decoded in parallel a batch at a time; each batch's kept
// samples are counted, the output grown by them at once and filled in parallel, each
// read at its own offset: the same output at any thread count, and an error is the first
// in order (the reads before it appended).
// With `reserve`, room for what a world time slice may keep (the counts of the blocks
// it meets) is reserved once the reads are planned: growing the output instead copied
// every sample about once more, faulted in twice the pages and held the old and the new
// array at once (docs/PERFORMANCE.md, "Memory").
template <class T, class Keep, class Emit>
Status gather_slice(const Store& store, const Hyperslice& slice, const std::vector<TileKey>& tiles,
                    const TileFilter* keep_tile, uint32_t selection_mask, bool reserve,
                    SliceStats* stats, const Keep& keep, const Emit& emit, std::vector<T>* out) {
  SliceStats st;
  st.tiles_total = store.tile_keys().size();
  const bool in_time = slice.is_world_time_slice();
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
    uint64_t kept = 0;  // samples the slice keeps of it
    size_t at = 0;      // where they go in *out
  };
  std::vector<Read> reads;
  uint64_t room = 0;  // the samples of the blocks met, with `reserve`
  reserve = reserve && in_time;
  for (const TileKey& k : tiles) {
    const TileMeta* meta = store.tile_meta(k);
    if (!slice.intersects(meta->bounds)) continue;  // tile culling by 4D bounds
    if (keep_tile && !(*keep_tile)(meta->bounds)) continue;
    if (selection_mask && !(meta->selection_bits & selection_mask))
      continue;  // none of the selection
    ++st.tiles_read;
    // (A tile cached whole is found there again when it is read: read_tile looks first.)
    if (in_time && meta->blocks.size() > 1 && !store.cached_tile(k)) {
      for (const TileBlock& b : meta->blocks) {
        if (!slice.intersects(b.bounds)) continue;
        if (selection_mask && !(b.selection_bits & selection_mask)) continue;
        st.bytes_read += b.size;
        ++st.blocks_read;
        room += b.count;  // what samples_in_blocks_met counts of this tile, in this walk
        reads.push_back(Read{k, meta, b, false, {}, Status::ok()});
      }
      continue;
    }
    if (reserve) room += samples_in_blocks_met(*meta, slice);
    st.bytes_read += meta->bytes;
    st.blocks_read += meta->blocks.size();
    reads.push_back(Read{k, meta, TileBlock{}, true, {}, Status::ok()});
  }
  if (reserve) out->reserve(out->size() + room);
  Status status = Status::ok();
  std::vector<size_t> misses;
  for (size_t first = 0; first < reads.size() && status.is_ok();) {
    size_t last = first, bytes = 0;
    while (last < reads.size() && (last == first || bytes < kSliceReadBatchBytes)) {
      bytes += (reads[last].whole ? reads[last].meta->count : reads[last].block.count) *
               sizeof(Hypersurfel);
      ++last;
    }
    // Cache hits are taken here, one thread: a lookup is a short critical section, and
    // two threads looking up a warm slice's blocks contended for the cache's mutex.
    misses.clear();
    for (size_t i = first; i < last; ++i) {
      Read& r = reads[i];
      r.handle = r.whole ? store.cached_tile(r.key) : store.cached_block(r.block.ref(r.key));
      if (!r.handle) misses.push_back(i);
    }
    tbb::parallel_for(size_t{0}, misses.size(), [&](size_t m) {
      Read& r = reads[misses[m]];
      r.status = r.whole ? store.read_tile(r.key, &r.handle)
                         : store.read_block_cached(r.block.ref(r.key), &r.handle);
    });
    tbb::parallel_for(first, last, [&](size_t i) {
      Read& r = reads[i];
      if (r.status.is_ok()) {
        for_each_kept_run(slice, in_time, r.handle.tile(), keep,
                          [&](uint32_t b, uint32_t e) { r.kept += e - b; });
      }
    });
    size_t end = out->size(), ok = first;
    for (; ok < last; ++ok) {
      Read& r = reads[ok];
      if (!r.status.is_ok()) {
        status = r.status;
        break;
      }
      st.samples_scanned += r.handle.tile().surfels.size();
      st.samples_kept += r.kept;
      r.at = end;
      end += r.kept;
    }
    out->resize(end);
    tbb::parallel_for(first, ok, [&](size_t i) {
      Read& r = reads[i];
      const std::vector<Hypersurfel>& surfels = r.handle.tile().surfels;
      T* dst = out->data() + r.at;
      for_each_kept_run(slice, in_time, r.handle.tile(), keep, [&](uint32_t b, uint32_t e) {
        for (uint32_t j = b; j < e; ++j) emit(surfels[j], dst++);
      });
      r.handle = TileCache::Handle();  // unpinned as soon as it is read
    });
    for (size_t i = ok; i < last; ++i) reads[i].handle = TileCache::Handle();
    first = last;
  }
  if (stats) stats->add(st);
  return status;
}

const auto keep_all = [](const Hypersurfel&) { return true; };
const auto copy_surfel = [](const Hypersurfel& s, Hypersurfel* o) { *o = s; };

}  // namespace

uint64_t samples_in_blocks_met(const Store& store, const Hyperslice& slice,
                               const std::vector<TileKey>& tiles, uint64_t* largest_tile) {
  uint64_t samples = 0, largest = 0;
  for (const TileKey& k : tiles) {
    const TileMeta* meta = store.tile_meta(k);
    if (!slice.intersects(meta->bounds)) continue;
    largest = std::max<uint64_t>(largest, meta->count);
    samples += samples_in_blocks_met(*meta, slice);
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

Status read_slice_surfels(const Store& store, const Hyperslice& slice,
                          std::vector<Hypersurfel>* out, SliceStats* stats) {
  const std::vector<TileKey> tiles = slice_candidate_tiles(store, slice);
  return gather_slice(store, slice, tiles, nullptr, 0, true, stats, keep_all, copy_surfel, out);
}

Status read_slice_surfels(const Store& store, const Hyperslice& slice, const TileFilter& keep_tile,
                          std::vector<Hypersurfel>* out, SliceStats* stats) {
  const std::vector<TileKey> tiles = slice_candidate_tiles(store, slice);
  return gather_slice(store, slice, tiles, &keep_tile, 0, false, stats, keep_all, copy_surfel, out);
}

Status read_slice(const Store& store, const Hyperslice& slice, uint32_t selection_mask,
                  std::vector<SliceSample>* out, SliceStats* stats) {
  const double dt = 1.0 / store.options().grid.fps;
  const bool in_time = slice.is_world_time_slice();
  const std::vector<TileKey> tiles = slice_candidate_tiles(store, slice);
  auto selected = [selection_mask](const Hypersurfel& s) {
    return selection_mask == 0 || (s.selection & selection_mask) != 0;
  };
  if (in_time) {
    return gather_slice(
        store, slice, tiles, nullptr, selection_mask, selection_mask == 0, stats, selected,
        [&](const Hypersurfel& s, SliceSample* o) { slice.project_in_time(s, o); }, out);
  }
  return gather_slice(
      store, slice, tiles, nullptr, selection_mask, selection_mask == 0, stats, selected,
      [&](const Hypersurfel& s, SliceSample* o) { slice.project(s, dt, o); }, out);
}

}  // namespace hv
