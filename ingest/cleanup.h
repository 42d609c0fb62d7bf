#pragma once
// Per-frame clean-up of back-projected samples: cross-camera redundancy reduction and
// outlier removal (paper Sect. 2: "redundancy elimination [19]", "point clustering
// [15]", "outlier removal [25]"). Both optional; pure functions, thread-safe.

#include <cstdint>
#include <vector>

#include "store/model/hypersurfel.h"

namespace hv {

struct CleanupStats {
  uint64_t merged_away = 0;       // samples dropped as redundant with another camera's
  uint64_t outliers_removed = 0;  // isolated samples dropped
  void add(const CleanupStats& o) {
    merged_away += o.merged_away;
    outliers_removed += o.outliers_removed;
  }
};

// Clusters the samples of one frame in cubic voxels of edge `voxel` (scene units) and,
// inside a voxel, by normal (within normal_deg of the cluster's first sample). A cluster
// seen by several cameras keeps only the samples of the camera that samples it most
// finely (smallest mean footprint |t1 x t2|, ties to the lower camera index), flagged
// kFlagMerged. Order of the kept samples is preserved.
void reduce_redundancy(std::vector<Hypersurfel>* frame, double voxel, double normal_deg,
                       CleanupStats* stats);

// Drops samples with fewer than min_neighbours other samples within `radius` (scene
// units) in the same frame: flying pixels and speckle. kd-tree range queries (nanoflann).
void remove_outliers(std::vector<Hypersurfel>* frame, double radius, int min_neighbours,
                     CleanupStats* stats);

}  // namespace hv
