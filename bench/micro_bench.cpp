// Google Benchmark micro-benchmarks of hot kernels: tile encode/decode, back-projection.
#include <benchmark/benchmark.h>

#include <random>

#include "ingest/backproject.h"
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

}  // namespace
}  // namespace hv
