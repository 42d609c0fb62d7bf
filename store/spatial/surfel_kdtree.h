#pragma once
// A nanoflann kd-tree over the positions of a vector of hypersurfels: the range and k-NN
// queries of ingest's outlier removal, the 3D paintbrush and the benchmarks; and
// knn_within, the k-NN query bounded by a radius that the graph cut and colour balance use.
// Header-only (nanoflann); the tree refers to the vector, which must outlive it.
// Thread-safety: queries on a built tree may run concurrently.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <nanoflann.hpp>
#include <vector>

#include "store/model/hypersurfel.h"

namespace hv {

struct SurfelCloud {
  const std::vector<Hypersurfel>& s;
  size_t kdtree_get_point_count() const { return s.size(); }
  float kdtree_get_pt(size_t i, size_t dim) const { return s[i].position[dim]; }
  template <class B>
  bool kdtree_get_bbox(B&) const {
    return false;
  }
};
using SurfelKdTree =
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, SurfelCloud>,
                                        SurfelCloud, 3, uint32_t>;

// A nanoflann result set holding the k nearest points at squared distance <= r2, nearest
// first (equal distances in the order found, as nanoflann's KNNResultSet). Starting the
// search with r2 as its worst distance, rather than filtering a plain k-NN answer, skips
// every subtree beyond the radius; the points kept are the same.
class KnnWithinResult {
 public:
  using DistanceType = float;
  using IndexType = uint32_t;
  KnnWithinResult(size_t k, float r2, uint32_t* idx, float* d2)
      : idx_(idx),
        d2_(d2),
        k_(k),
        bound_(std::nextafter(r2, std::numeric_limits<float>::infinity())) {}
  size_t size() const { return n_; }
  bool full() const { return n_ == k_; }
  float worstDist() const { return n_ == k_ ? d2_[k_ - 1] : bound_; }
  bool addPoint(float d, uint32_t i) {
    // nanoflann tests a leaf's points against the worst distance at the leaf's start.
    if (n_ == k_ && !(d < d2_[k_ - 1])) return true;
    size_t at = n_ < k_ ? n_++ : k_ - 1;  // a full set drops its farthest
    for (; at > 0 && d2_[at - 1] > d; --at) idx_[at] = idx_[at - 1], d2_[at] = d2_[at - 1];
    idx_[at] = i, d2_[at] = d;
    return true;
  }

 private:
  uint32_t* idx_;
  float* d2_;
  size_t k_, n_ = 0;
  float bound_;
};

// The k nearest points of `tree` within squared distance r2 of p, into idx/d2 (room for
// k each); returns how many.
template <class Tree>
size_t knn_within(const Tree& tree, const float* p, size_t k, float r2, uint32_t* idx, float* d2) {
  if (k == 0) return 0;
  KnnWithinResult result(k, r2, idx, d2);
  tree.findNeighbors(result, p, nanoflann::SearchParams());
  return result.size();
}

}  // namespace hv
