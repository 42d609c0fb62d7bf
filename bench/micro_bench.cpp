// Google Benchmark micro-benchmarks of hot kernels: tile encode/decode, back-projection,
// the tile lookup of a single-frame slice as the sequence grows.
#include <benchmark/benchmark.h>

#include <random>

#include "ingest/backproject.h"
#include "ops/ops.h"
#include "store/tile_codec.h"

namespace hv {
namespace {

std::vector<Hypersurfel> surfels(size_t n) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(0.0f, 0.49f);
  std::vector<Hypersurfel> s(n);
  for (Hypersurfel& h : s) {
    h = Hypersurfel{};
    for (int a = 0; a < 3; ++a) {
      h.position[a] = u(rng);
      h.t1[a] = 0.01f * u(rng);
      h.t2[a] = 0.01f * u(rng);
      h.normal[a] = u(rng);
      h.colour[a] = static_cast<uint8_t>(rng());
    }
    derive_normal(&h);
  }
  return s;
}

void BM_EncodeTile(benchmark::State& state, TileCodec codec) {
  const auto s = surfels(static_cast<size_t>(state.range(0)));
  Grid g;
  for (auto _ : state) {
    benchmark::DoNotOptimize(encode_tile_block(g, codec, 3, TileKey{}, s.data(), s.size()));
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK_CAPTURE(BM_EncodeTile, zstd, TileCodec::kZstd)->Arg(4096)->Arg(65536);
BENCHMARK_CAPTURE(BM_EncodeTile, zstd_q16, TileCodec::kZstdQ16)->Arg(65536);

void BM_DecodeTile(benchmark::State& state) {
  const auto s = surfels(static_cast<size_t>(state.range(0)));
  Grid g;
  const EncodedBlock b = encode_tile_block(g, TileCodec::kZstd, 3, TileKey{}, s.data(), s.size());
  std::vector<Hypersurfel> out;
  for (auto _ : state) {
    out.clear();
    benchmark::DoNotOptimize(decode_tile_block(b.bytes, g, TileKey{}, "bench", &out));
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_DecodeTile)->Arg(4096)->Arg(65536);

void BM_Backproject(benchmark::State& state) {
  Camera cam;
  cam.width = 640;
  cam.height = 480;
  cam.K << 580, 0, 319.5, 0, 580, 239.5, 0, 0, 1;
  FrameImages img;
  img.width = cam.width;
  img.height = cam.height;
  img.rgb.assign(640 * 480 * 3, 100);
  img.depth.resize(640 * 480);
  for (int r = 0; r < 480; ++r) {
    for (int c = 0; c < 640; ++c) img.depth[r * 640 + c] = 2.0f + 0.001f * c;
  }
  std::vector<Hypersurfel> out;
  for (auto _ : state) {
    out.clear();
    BackprojectStats st;
    backproject_view(cam, 0, img, false, 0.0f, BackprojectOptions{}, &out, &st);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * 640 * 480);
}
BENCHMARK(BM_Backproject);

// A store of `frames` frames, 50 tiles a slab of 8 frames, 8 samples a tile, in memory.
std::unique_ptr<Store> long_store(Env* env, int frames) {
  std::unique_ptr<Store> store;
  StoreOptions so;
  if (!Store::create(env, "/s", so, size_t{1} << 30, &store).is_ok()) return nullptr;
  if (!store->begin_txn("bench", "{}").is_ok()) return nullptr;
  const Grid& g = so.grid;
  for (int slab = 0; slab * g.cell_frames < frames; ++slab) {
    for (int x = 0; x < 50; ++x) {
      const TileKey key{x, 0, 0, slab};
      std::vector<Hypersurfel> s(8);
      for (int i = 0; i < 8; ++i) {
        s[i] = Hypersurfel{};
        s[i].position[0] = static_cast<float>((x + 0.5) * g.cell_size);
        s[i].position[1] = s[i].position[2] = 0.1f;
        s[i].t = static_cast<float>((slab * g.cell_frames + i) / g.fps);
      }
      if (!store->append_block(encode_tile_block(g, so.codec, 1, key, s.data(), s.size())).is_ok())
        return nullptr;
    }
  }
  if (!store->commit_txn().is_ok()) return nullptr;
  return store;
}

// Finding one frame's tiles as the sequence grows: scanning every tile's bounds (how the
// slice reader did it) against the store's time-cell index (slice_candidate_tiles).
void BM_FrameTileLookup(benchmark::State& state, bool indexed) {
  const int frames = static_cast<int>(state.range(0));
  std::unique_ptr<Env> env = new_mem_env();
  std::unique_ptr<Store> store = long_store(env.get(), frames);
  if (!store) return state.SkipWithError("store");
  int f = 0;
  size_t found = 0;
  for (auto _ : state) {
    const Hyperslice slice = Hyperslice::time_range(f, f, store->options().grid.fps);
    if (indexed) {
      for (const TileKey& k : slice_candidate_tiles(*store, slice))
        found += slice.intersects(store->tile_meta(k)->bounds);
    } else {
      for (const TileKey& k : store->tile_keys())
        found += slice.intersects(store->tile_meta(k)->bounds);
    }
    f = (f + 7919) % frames;
  }
  benchmark::DoNotOptimize(found);
  state.counters["tiles"] = static_cast<double>(store->tile_keys().size());
}
BENCHMARK_CAPTURE(BM_FrameTileLookup, scan, false)
    ->Arg(100)
    ->Arg(1000)
    ->Arg(10000)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_FrameTileLookup, indexed, true)
    ->Arg(100)
    ->Arg(1000)
    ->Arg(10000)
    ->Unit(benchmark::kMicrosecond);

// One frame's whole slice read from that store, every tile in the cache.
void BM_SingleFrameSlice(benchmark::State& state) {
  const int frames = static_cast<int>(state.range(0));
  std::unique_ptr<Env> env = new_mem_env();
  std::unique_ptr<Store> store = long_store(env.get(), frames);
  if (!store) return state.SkipWithError("store");
  std::vector<Hypersurfel> out;
  int f = 0;
  for (auto _ : state) {
    out.clear();
    if (!read_slice_surfels(*store, Hyperslice::time_range(f, f, store->options().grid.fps), &out,
                            nullptr)
             .is_ok()) {
      return state.SkipWithError("read");
    }
    f = (f + 7919) % frames;
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["tiles"] = static_cast<double>(store->tile_keys().size());
}
BENCHMARK(BM_SingleFrameSlice)->Arg(100)->Arg(1000)->Arg(10000)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace hv
