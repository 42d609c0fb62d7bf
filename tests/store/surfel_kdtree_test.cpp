// knn_within (store/spatial/surfel_kdtree.h) returns exactly what nanoflann's plain k-NN query
// filtered by the radius returns: the same points in the same order, ties included.
#include "store/spatial/surfel_kdtree.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <random>

namespace hv {
namespace {

// A dense patch, a sparse scatter around it and every tenth point duplicated (equal
// distances, the case a careless result set gets wrong).
std::vector<Hypersurfel> cloud(size_t n) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> dense(0.0f, 0.2f), sparse(-1.0f, 1.0f);
  std::vector<Hypersurfel> s;
  for (size_t i = 0; i < n; ++i) {
    Hypersurfel h{};
    const bool far = i % 4 == 0;
    for (int d = 0; d < 3; ++d)
      h.position[d] = far ? sparse(rng) : d == 2 ? 0.001f * dense(rng) : dense(rng);
    s.push_back(h);
    if (i % 10 == 0) s.push_back(h);
  }
  return s;
}

TEST(KnnWithin, SameAsFilteredKnn) {
  const std::vector<Hypersurfel> s = cloud(20000);
  const SurfelCloud c{s};
  SurfelKdTree tree(3, c, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  tree.buildIndex();
  const float r2 = 0.004f * 0.004f;
  size_t queries = 0, found = 0, short_answers = 0;
  for (size_t k : {1, 5, 9}) {
    for (size_t i = 0; i < s.size(); i += 3) {
      std::vector<uint32_t> ia(k), ib(k);
      std::vector<float> da(k), db(k);
      const size_t na = tree.knnSearch(s[i].position, k, ia.data(), da.data());
      size_t m = 0;
      for (size_t q = 0; q < na; ++q) {
        if (da[q] <= r2) ia[m] = ia[q], da[m] = da[q], ++m;
      }
      const size_t nb = knn_within(tree, s[i].position, k, r2, ib.data(), db.data());
      ASSERT_EQ(nb, m) << "query " << i << ", k " << k;
      for (size_t q = 0; q < m; ++q) {
        ASSERT_EQ(ib[q], ia[q]) << "query " << i << ", k " << k << ", rank " << q;
        ASSERT_EQ(db[q], da[q]);
      }
      ++queries, found += nb, short_answers += nb < k;
    }
  }
  std::printf(
      "knn_within: %zu queries, %zu points found, %zu answers short of k (points beyond the "
      "radius)\n",
      queries, found, short_answers);
  EXPECT_GT(short_answers, queries / 10);  // the sparse points: the bound was exercised
  EXPECT_LT(short_answers, queries);
  EXPECT_EQ(knn_within(tree, s[0].position, 0, r2, nullptr, nullptr), 0u);
}

}  // namespace
}  // namespace hv
