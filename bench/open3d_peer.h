#pragma once
// Open3D beside hv in the same run (hv_bench --workloads open3d): its RGB-D chain (read
// the colour and depth images, make the RGB-D image, back-project it, estimate normals,
// write a binary PLY) against hv's ingest of the same frames, and its KDTreeFlann against
// hv's nanoflann queries. Open3D's headers stay in this translation unit; built only where
// libopen3d-dev is installed (scripts/install-bench-deps.sh; hv itself does not need it).
#include <array>
#include <string>
#include <vector>

namespace hv::bench {

// One camera's frame as Open3D's chain takes it.
struct Open3dFrame {
  std::string colour;  // an 8-bit RGB PNG or JPEG
  std::string depth;   // a 16-bit PNG, `depth_scale` levels a metre
  int width = 0, height = 0;
  std::array<double, 9> K{};                 // row-major
  std::array<double, 16> world_to_camera{};  // row-major 4 x 4
};

struct Open3dChain {
  double seconds = 0;  // all frames, files read to PLY written
  size_t points = 0;
};

// The chain over every frame, one PLY a frame into out_dir; normals from the 9 nearest
// points (Open3D's own OpenMP threading; the bench does not limit it).
Open3dChain open3d_rgbd_chain(const std::vector<Open3dFrame>& frames, double depth_scale,
                              double depth_trunc, const std::string& out_dir);

// Seconds for a k-NN query of every point over Open3D's KDTreeFlann (built first,
// untimed), on `threads` threads.
double open3d_knn_seconds(const std::vector<std::array<float, 3>>& points, int k, int threads);

}  // namespace hv::bench
