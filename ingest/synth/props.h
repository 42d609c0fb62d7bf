#pragma once
// hv synth --props: the media the compositing shot places in a capture (paper Fig. 10-12),
// made procedurally so the demo needs no files from outside: a teapot (a closed surface
// of revolution with a spout and a handle, as an OBJ with texture coordinates, its MTL
// and a patterned texture), a poster image and a short clip as an image sequence.
// Deterministic: the same files every time.

#include <string>

#include "store/base/status.h"

namespace hv {

struct SynthProps {
  std::string teapot;  // DIR/teapot.obj (with teapot.mtl and teapot.png beside it)
  std::string poster;  // DIR/poster.png
  std::string clip;    // DIR/clip/frame-{frame:04}.png, frames 0 to clip_frames - 1
  int clip_frames = 0;
};

// Writes them into `dir` (created if needed). The teapot stands on y = 0, its body
// 1 unit across and about 0.9 high, its spout towards +x; counter-clockwise faces from
// outside.
Status write_synth_props(const std::string& dir, SynthProps* out);

}  // namespace hv
