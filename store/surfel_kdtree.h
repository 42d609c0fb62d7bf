#pragma once
// A nanoflann kd-tree over the positions of a vector of hypersurfels: the range and k-NN
// queries of ingest's outlier removal, the 3D paintbrush and the benchmarks.
// Header-only (nanoflann); the tree refers to the vector, which must outlive it.
// Thread-safety: queries on a built tree may run concurrently.

#include <nanoflann.hpp>
#include <vector>

#include "store/hypersurfel.h"

namespace hv {

struct SurfelCloud {
  const std::vector<Hypersurfel>& s;
  size_t kdtree_get_point_count() const { return s.size(); }
  float kdtree_get_pt(size_t i, size_t dim) const { return s[i].position[dim]; }
  template <class B>
  bool kdtree_get_bbox(B&) const { return false; }
};
using SurfelKdTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, SurfelCloud>,
                                                         SurfelCloud, 3, uint32_t>;

}  // namespace hv
