#include "ingest/cleanup.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "store/spatial/surfel_kdtree.h"

namespace hv {
namespace {

struct VoxelKey {
  int64_t x, y, z;
  bool operator==(const VoxelKey& o) const { return x == o.x && y == o.y && z == o.z; }
};
struct VoxelHash {
  size_t operator()(const VoxelKey& k) const {
    return static_cast<size_t>((k.x * 73856093) ^ (k.y * 19349663) ^ (k.z * 83492791));
  }
};

float footprint(const Hypersurfel& s) {
  const float cx = s.t1[1] * s.t2[2] - s.t1[2] * s.t2[1];
  const float cy = s.t1[2] * s.t2[0] - s.t1[0] * s.t2[2];
  const float cz = s.t1[0] * s.t2[1] - s.t1[1] * s.t2[0];
  return std::sqrt(cx * cx + cy * cy + cz * cz);
}

}  // namespace

void reduce_redundancy(std::vector<Hypersurfel>* frame, double voxel, double normal_deg,
                       CleanupStats* stats) {
  if (!(voxel > 0) || frame->empty()) return;
  std::vector<Hypersurfel>& s = *frame;
  std::unordered_map<VoxelKey, std::vector<uint32_t>, VoxelHash> voxels;
  voxels.reserve(s.size() / 2);
  for (uint32_t i = 0; i < s.size(); ++i) {
    VoxelKey k{static_cast<int64_t>(std::floor(s[i].position[0] / voxel)),
               static_cast<int64_t>(std::floor(s[i].position[1] / voxel)),
               static_cast<int64_t>(std::floor(s[i].position[2] / voxel))};
    voxels[k].push_back(i);
  }
  const float cos_n = static_cast<float>(std::cos(normal_deg * M_PI / 180.0));
  std::vector<uint8_t> keep(s.size(), 1);
  std::vector<int> cluster;
  for (auto& [key, members] : voxels) {
    if (members.size() < 2) continue;
    // Greedy normal clusters, seeded in sample order (deterministic).
    cluster.assign(members.size(), -1);
    for (size_t a = 0; a < members.size(); ++a) {
      if (cluster[a] >= 0) continue;
      cluster[a] = static_cast<int>(a);
      const Hypersurfel& seed = s[members[a]];
      bool multi = false;
      for (size_t b = a + 1; b < members.size(); ++b) {
        if (cluster[b] >= 0) continue;
        const Hypersurfel& o = s[members[b]];
        const float dot = seed.normal[0] * o.normal[0] + seed.normal[1] * o.normal[1] +
                          seed.normal[2] * o.normal[2];
        if (dot >= cos_n) {
          cluster[b] = static_cast<int>(a);
          multi |= o.camera != seed.camera;
        }
      }
      if (!multi) continue;
      // Mean footprint per camera within this cluster; the finest camera wins.
      std::unordered_map<uint16_t, std::pair<double, int>> per_cam;
      for (size_t b = a; b < members.size(); ++b) {
        if (cluster[b] != static_cast<int>(a)) continue;
        auto& pc = per_cam[s[members[b]].camera];
        pc.first += footprint(s[members[b]]);
        pc.second += 1;
      }
      uint16_t best = 0;
      double best_fp = INFINITY;
      for (const auto& [cam, pc] : per_cam) {
        const double fp = pc.first / pc.second;
        if (fp < best_fp || (fp == best_fp && cam < best)) {
          best_fp = fp;
          best = cam;
        }
      }
      for (size_t b = a; b < members.size(); ++b) {
        if (cluster[b] != static_cast<int>(a)) continue;
        Hypersurfel& o = s[members[b]];
        if (o.camera == best) {
          o.flags |= kFlagMerged;
        } else {
          keep[members[b]] = 0;
        }
      }
    }
  }
  size_t w = 0;
  for (size_t i = 0; i < s.size(); ++i) {
    if (keep[i]) s[w++] = s[i];
  }
  stats->merged_away += s.size() - w;
  s.resize(w);
}

void remove_outliers(std::vector<Hypersurfel>* frame, double radius, int min_neighbours,
                     CleanupStats* stats) {
  if (!(radius > 0) || min_neighbours <= 0 || frame->empty()) return;
  std::vector<Hypersurfel>& s = *frame;
  SurfelCloud cloud{s};
  SurfelKdTree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  tree.buildIndex();
  const float r2 = static_cast<float>(radius * radius);
  std::vector<uint8_t> keep(s.size(), 1);
  std::vector<std::pair<uint32_t, float>> hits;
  nanoflann::SearchParams params;
  params.sorted = false;
  for (size_t i = 0; i < s.size(); ++i) {
    hits.clear();
    const size_t found = tree.radiusSearch(s[i].position, r2, hits, params);
    if (static_cast<int>(found) - 1 < min_neighbours) keep[i] = 0;  // found includes itself
  }
  size_t w = 0;
  for (size_t i = 0; i < s.size(); ++i) {
    if (keep[i]) s[w++] = s[i];
  }
  stats->outliers_removed += s.size() - w;
  s.resize(w);
}

}  // namespace hv
