#pragma once
// PCL's MinCutSegmentation (Golovinskiy and Funkhouser's min-cut segmentation) on plain
// arrays, so that PCL's headers stay in one translation unit. Built only where PCL is
// installed (Debian libpcl-dev; not a dependency of hv itself).
#include <array>
#include <vector>

namespace hv::bench {

struct PclCutInput {
  std::vector<std::array<float, 3>> points;  // z up, as PCL's background penalty assumes
  std::vector<int> object, background;       // indices of seed points
  double sigma = 0.25, radius = 0.5, source_weight = 0.8;
  int neighbours = 14;
};

// Fills *object with the indices PCL labels foreground; returns the seconds extract() took.
double pcl_min_cut(const PclCutInput& in, std::vector<int>* object);

}  // namespace hv::bench
