#pragma once
// A small synthetic capture ingested into a store, shared by the ops/render/jobs tests.
#include <string>

#include "ingest/ingest.h"
#include "ingest/synth/synth.h"
#include "tests/support/test_support.h"

namespace hv::test {

struct SynthStore {
  ScratchDir dir{"synthstore"};
  Capture capture;
  std::string store;
  explicit SynthStore(const SynthOptions& o, double merge_voxel_m = 0.0,
                      TileCodec codec = TileCodec::kZstd) {
    store = dir / "store";
    Status s = synthesise(o, dir / "cap", &capture);
    if (!s.is_ok()) throw std::runtime_error(s.to_string());
    std::unique_ptr<Store> st;
    StoreOptions so;
    so.grid.fps = capture.fps;
    so.codec = codec;
    s = Store::create(Env::posix(), store, so, 1 << 20, &st);
    IngestOptions io;
    io.merge_voxel_m = merge_voxel_m;
    IngestReport r;
    if (s.is_ok()) s = ingest_capture(capture, st.get(), io, &r);
    if (!s.is_ok()) throw std::runtime_error(s.to_string());
  }
};

// A synthetic capture of `cameras` cameras at width x height for `frames` frames.
inline SynthOptions synth_options(int cameras, int width, int height, int frames) {
  SynthOptions o;
  o.cameras = cameras;
  o.width = width;
  o.height = height;
  o.frames = frames;
  return o;
}

inline SynthOptions small_synth(int frames = 6) {
  SynthOptions o;
  o.cameras = 3;
  o.width = 160;
  o.height = 120;
  o.frames = frames;
  return o;
}

}  // namespace hv::test
