#pragma once
// The nearest-point forward warp: each sample to its nearest pixel, the nearest depth
// wins, no footprint and no blending. The cheapest point render there is, so the floor
// any splatter is measured against (hv_bench's quality and splat workloads, the splat
// tests); not a render mode.
#include <cstdint>
#include <vector>

#include "ops/slice.h"
#include "store/model/camera.h"

namespace hv {

struct PointWarp {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> rgb;  // 8-bit sRGB as stored, 0 where no sample landed
  std::vector<uint8_t> hit;  // 1 where a sample landed
  std::vector<float> z;      // its camera depth, +inf elsewhere
};

void forward_warp(const std::vector<SliceSample>& samples, const Camera& camera, PointWarp* out);

}  // namespace hv
