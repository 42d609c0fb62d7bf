#pragma once
// Deterministic pseudo-random hypersurfels for store tests.
#include <cstdint>
#include <random>
#include <vector>

#include "store/model/grid.h"
#include "store/model/hypersurfel.h"

namespace hv::test {

// n surfels inside tile `key` of `grid`, every attribute filled.
inline std::vector<Hypersurfel> random_surfels(const Grid& grid, const TileKey& key, size_t n,
                                               uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> unit(0.0f, 0.999f), sym(-1.0f, 1.0f);
  std::vector<Hypersurfel> out(n);
  uint64_t index = 0;
  for (Hypersurfel& s : out) {
    s = Hypersurfel{};
    // Ids and objects without drawing from rng: the v1 fixture was made from its sequence.
    s.id = ((uint64_t{seed} << 32) | index) * 0x9E3779B97F4A7C15ull;
    s.object = static_cast<uint32_t>(index++ % 3);
    const int32_t k[3] = {key.x, key.y, key.z};
    for (int a = 0; a < 3; ++a) {
      s.position[a] = static_cast<float>((k[a] + unit(rng)) * grid.cell_size);
      s.t1[a] = 0.01f * sym(rng);
      s.t2[a] = 0.01f * sym(rng);
      s.normal[a] = sym(rng);
      s.colour[a] = static_cast<uint8_t>(rng());
    }
    const int frame = key.t * grid.cell_frames + static_cast<int>(rng() % grid.cell_frames);
    s.t = static_cast<float>(frame / grid.fps);
    s.flags = static_cast<uint8_t>(rng() & 7);
    derive_normal(&s);  // normals are a function of the tangents (hypersurfel.h)
    s.camera = static_cast<uint16_t>(rng() % 8);
    s.label = rng() % 6;
    s.selection = rng();
  }
  return out;
}

}  // namespace hv::test
