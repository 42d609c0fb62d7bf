#pragma once
// The small store the store fuzz targets start from (hv_fuzz and the libFuzzer
// harnesses): in memory, deterministic, holding every kind of manifest record (an
// ingest with checkpoints, a select, an aborted and a pending transaction).
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "store/env.h"
#include "store/store.h"
#include "store/tile_codec.h"

namespace hv {

// The seed is fixed: a step of it that fails is a bug of the store, not an input.
inline void seed_ok(const Status& s) {
  if (s.is_ok()) return;
  std::fprintf(stderr, "seed_store: %s\n", s.to_string().c_str());
  std::abort();
}

inline std::unique_ptr<Env> seed_store(const std::string& path) {
  auto env = new_mem_env();
  StoreOptions so;
  so.grid.cell_size = 0.5;
  so.grid.cell_frames = 4;
  so.grid.fps = 25;
  std::unique_ptr<Store> s;
  seed_ok(Store::create(env.get(), path, so, 1 << 20, &s));
  auto frame = [&](int f) {
    for (int i = 0; i < 2; ++i) {
      std::vector<Hypersurfel> v(20);
      for (size_t k = 0; k < v.size(); ++k) {
        v[k] = Hypersurfel{};
        v[k].position[0] = static_cast<float>(0.5 * i + 0.01 * k);
        v[k].t = static_cast<float>(f / 25.0);
        v[k].t1[0] = 0.01f;
        v[k].t2[1] = 0.01f;
        derive_normal(&v[k]);
      }
      const TileKey key{i, 0, 0, f / 4};
      seed_ok(s->append_block(encode_tile_block(so.grid, so.codec, 1, key, v.data(), v.size())));
    }
    seed_ok(s->checkpoint({f}, "{}"));
  };
  seed_ok(s->begin_txn("ingest", "{}"));
  frame(0);
  frame(1);
  seed_ok(s->commit_txn());
  seed_ok(s->begin_txn("select", "{}"));
  seed_ok(s->replace_tile(TileKey{0, 0, 0, 0}));
  seed_ok(s->set_selections({{"a", SelectionInfo{0, 3}}}));
  seed_ok(s->checkpoint({}, "{}"));
  seed_ok(s->commit_txn());
  seed_ok(s->begin_txn("ingest", "{}"));
  seed_ok(s->abort_txn());
  seed_ok(s->begin_txn("ingest", "{}"));
  frame(5);
  return env;
}

}  // namespace hv
