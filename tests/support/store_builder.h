#pragma once
// Builds small stores for tests: each call writes one committed transaction of a few
// tiles of random surfels.
#include <gtest/gtest.h>

#include "store/store.h"
#include "tests/support/surfels.h"

namespace hv::test {

inline StoreOptions small_options() {
  StoreOptions o;
  o.grid.cell_size = 0.5;
  o.grid.cell_frames = 4;
  o.grid.fps = 25;
  return o;
}

// Appends `tiles` blocks for frames [frame, frame+1) and checkpoints; does not commit.
inline Status write_frame(Store* s, int frame, int tiles, uint32_t seed) {
  const Grid& g = s->options().grid;
  for (int i = 0; i < tiles; ++i) {
    const TileKey key{i, 0, 0, frame / g.cell_frames};
    auto surfels = random_surfels(g, key, 200 + 10 * i, seed * 977 + i);
    for (Hypersurfel& h : surfels) h.t = static_cast<float>(frame / g.fps);
    HV_RETURN_IF_ERROR(s->append_block(
        encode_tile_block(g, s->options().codec, 3, key, surfels.data(), surfels.size())));
  }
  return s->checkpoint({frame}, "{}");
}

// Decoded content of every visible tile, concatenated in key order.
inline std::vector<Hypersurfel> all_surfels(const Store& s) {
  std::vector<Hypersurfel> out;
  for (const TileKey& k : s.tile_keys()) {
    TileCache::Handle h;
    Status st = s.read_tile(k, &h);
    EXPECT_TRUE(st.is_ok()) << st.to_string();
    if (!st.is_ok()) return out;
    out.insert(out.end(), h.tile().surfels.begin(), h.tile().surfels.end());
  }
  return out;
}

}  // namespace hv::test
