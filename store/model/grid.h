#pragma once
// The regular 4D grid of the spacetime tile store (paper Sect. 6: "a regular grid ...
// stored as a spatial hash map"). A tile is one grid cell: cell_size scene units in
// x, y, z and cell_frames frames in t. Keys are integer cell coordinates; their hash
// addresses tiles in memory. Plain values, thread-safe to share.

#include <cmath>
#include <cstdint>
#include <functional>
#include <string>

namespace hv {

struct TileKey {
  int32_t x = 0, y = 0, z = 0, t = 0;
  bool operator==(const TileKey& o) const { return x == o.x && y == o.y && z == o.z && t == o.t; }
  bool operator!=(const TileKey& o) const { return !(*this == o); }
  bool operator<(const TileKey& o) const {
    if (t != o.t) return t < o.t;
    if (z != o.z) return z < o.z;
    if (y != o.y) return y < o.y;
    return x < o.x;
  }
  uint64_t hash() const;
  std::string to_string() const;
};

struct TileKeyHash {
  size_t operator()(const TileKey& k) const { return static_cast<size_t>(k.hash()); }
};

// Axis-aligned 4D box (x, y, z, t).
struct Bounds4 {
  float lo[4] = {INFINITY, INFINITY, INFINITY, INFINITY};
  float hi[4] = {-INFINITY, -INFINITY, -INFINITY, -INFINITY};
  bool empty() const { return lo[0] > hi[0]; }
  // A NaN coordinate leaves the box as it was, as std::fmin / std::fmax would (which are
  // calls into libm on x86-64 without -ffast-math: 2 % of an ingest, once a sample).
  void extend(const float p[4]) {
    for (int i = 0; i < 4; ++i) {
      lo[i] = p[i] < lo[i] ? p[i] : lo[i];
      hi[i] = p[i] > hi[i] ? p[i] : hi[i];
    }
  }
  void extend(const Bounds4& b) {
    if (b.empty()) return;
    extend(b.lo);
    extend(b.hi);
  }
  std::string to_string() const;
};

struct Grid {
  double cell_size = 0.5;   // scene units per tile edge in x, y, z
  int32_t cell_frames = 8;  // frames per tile in t
  double fps = 25.0;        // time of frame f is f / fps

  // Frame index recovered from time, rounded, so t = f / fps maps to frame f exactly
  // (monotone in t).
  int64_t frame_of_time(double t) const { return static_cast<int64_t>(std::floor(t * fps + 0.5)); }
  // The time cell (TileKey::t) of a frame.
  int32_t cell_of_frame(int64_t frame) const {
    return static_cast<int32_t>(std::floor(static_cast<double>(frame) / cell_frames));
  }
  TileKey key_of(const float p[3], float t) const {
    auto cell = [&](float v) { return static_cast<int32_t>(std::floor(v / cell_size)); };
    return TileKey{cell(p[0]), cell(p[1]), cell(p[2]), cell_of_frame(frame_of_time(t))};
  }
  // The spatial origin of a tile (its lowest corner), for tile-local quantisation.
  void tile_origin(const TileKey& k, double out[3]) const {
    out[0] = k.x * cell_size;
    out[1] = k.y * cell_size;
    out[2] = k.z * cell_size;
  }
};

}  // namespace hv
