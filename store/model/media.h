#pragma once
// Media a compositing step places in the scene (ops/media.h), as the data model holds them
// once read (ingest/media/): an 8-bit sRGB image and a triangle mesh.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

namespace hv {

// An 8-bit sRGB image, rows from the top.
struct RgbImage {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;  // 3 per pixel
};

// A triangle mesh (composite.mesh): vertices in scene units, counter-clockwise faces
// seen from outside, and optionally texture coordinates, one triple per triangle (OBJ's
// convention: u along the image's rows, v up from its bottom edge; repeats outside [0, 1]).
struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<uint32_t, 3>> triangles;
  std::vector<std::array<Eigen::Vector2d, 3>> uv;  // empty, or one per triangle
};

}  // namespace hv
