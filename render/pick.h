#pragma once
// Picking: the front surface under a screen point, from a rendered z-buffer (Sect. 4.1:
// the 3D paintbrush's sphere centres; screen strokes of the graph cut). Plain values in,
// plain values out; thread-safe.

#include <Eigen/Core>

#include "render/image.h"
#include "store/model/camera.h"

namespace hv {

enum class PickDepth { kNearest, kMedian };

// The camera depth of the surface under pixel (column, row) of `zbuffer`, rendered by
// `camera`: the nearest, or the median, depth over the pixels a sphere of `radius` scene
// units there covers. False when no opaque surface (alpha >= 0.5) lies under the pixel.
bool pick_depth(const Image& zbuffer, const Camera& camera, int column, int row, double radius,
                PickDepth mode, float* depth);

// The world point at camera depth `depth` under pixel (column, row).
Eigen::Vector3d pick_point(const Camera& camera, int column, int row, float depth);

}  // namespace hv
