// NeighbourGrid (store/spatial/neighbour_grid.h) answers the bounded k-NN query exactly: the same
// points, distances and order (equal distances by lower index) as a scan of every point,
// and the same points as nanoflann where no two distances tie.
#include "store/spatial/neighbour_grid.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <utility>
#include <vector>

#include "store/spatial/surfel_kdtree.h"

namespace hv {
namespace {

struct Point {
  float p[3];
  float pad;  // a stride other than 12 bytes
};

// The k nearest within r2 by scanning every point: (distance, index) order.
std::vector<std::pair<float, uint32_t>> scan(const std::vector<Point>& pts, const float* q,
                                             size_t k, float r2) {
  std::vector<std::pair<float, uint32_t>> all;
  for (size_t i = 0; i < pts.size(); ++i) {
    const float dx = q[0] - pts[i].p[0], dy = q[1] - pts[i].p[1], dz = q[2] - pts[i].p[2];
    const float d = dx * dx + dy * dy + dz * dz;
    if (d <= r2) all.emplace_back(d, static_cast<uint32_t>(i));
  }
  std::sort(all.begin(), all.end());
  all.resize(std::min(all.size(), k));
  return all;
}

// A tilted patch, a sparse scatter, points on the cells' faces (integer multiples of the
// side, so equal distances), duplicates, and points far beyond the grid's 2^20 cells.
std::vector<Point> cloud(size_t n, float side) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(0.0f, 1.0f), s(-0.5f, 0.5f);
  std::vector<Point> pts;
  for (size_t i = 0; i < n; ++i) {
    Point a{};
    switch (i % 5) {
      case 0:
        for (float& v : a.p) v = s(rng);
        break;
      case 1:
        for (float& v : a.p) v = side * static_cast<float>(static_cast<int>(u(rng) * 12) - 6);
        break;
      default: {
        const float x = 0.3f * u(rng), y = 0.3f * u(rng);
        a.p[0] = x, a.p[1] = y, a.p[2] = 0.4f * x - 0.2f * y;
      }
    }
    pts.push_back(a);
    if (i % 13 == 0) pts.push_back(a);
  }
  for (float far : {3e6f, -3e6f})
    pts.push_back(Point{{far, 0.0f, far}, 0.0f}), pts.push_back(Point{{far, 0.01f, far}, 0.0f});
  return pts;
}

void expect_exact(const std::vector<Point>& pts, double side, int reach, float r, size_t k,
                  const char* what) {
  const NeighbourGrid grid(pts[0].p, sizeof(Point), pts.size(), side);
  ASSERT_EQ(grid.size(), pts.size());
  NeighbourGrid::Candidates cand;
  std::vector<uint32_t> idx(k);
  std::vector<float> d2(k);
  size_t queries = 0, found = 0, ties = 0;
  for (size_t c = 0; c < grid.cells(); ++c) {
    grid.gather(grid.cell(c), reach, &cand);
    for (size_t g = grid.cell_begin(c); g < grid.cell_begin(c + 1); ++g) {
      const uint32_t i = grid.point(g);
      ASSERT_EQ(grid.position(g)[0], pts[i].p[0]);
      const auto want = scan(pts, pts[i].p, k, r * r);
      const size_t got = cand.knn_within(pts[i].p, k, r * r, idx.data(), d2.data());
      ASSERT_EQ(got, want.size()) << what << ": point " << i;
      for (size_t q = 0; q < got; ++q) {
        ASSERT_EQ(idx[q], want[q].second) << what << ": point " << i << ", rank " << q;
        ASSERT_EQ(d2[q], want[q].first);
        ties += q > 0 && d2[q] == d2[q - 1];
      }
      ++queries, found += got;
    }
  }
  std::printf("%s: %zu queries, %zu cells, %zu found, %zu equal distances\n", what, queries,
              grid.cells(), found, ties);
  EXPECT_EQ(queries, pts.size());
  EXPECT_GT(ties, queries / 10);  // the ties were exercised
}

TEST(NeighbourGrid, AnswersAsAScanOfEveryPoint) {
  const std::vector<Point> pts = cloud(6000, 0.02f);
  expect_exact(pts, 0.02, 1, 0.02f, 9, "reach 1, r = side");
  expect_exact(pts, 0.02, 2, 0.04f, 5, "reach 2, r = 2 side");
  expect_exact(pts, 0.05, 1, 0.03f, 3, "reach 1, r < side");
}

TEST(NeighbourGrid, FindsWhatNanoflannFinds) {
  // No ties: random points. The grid's candidates from another grid of the same side (the
  // graph cut's next frame) against nanoflann's tree of that frame.
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-0.3f, 0.3f);
  std::vector<Hypersurfel> a(20000), b(20000);
  for (auto* v : {&a, &b}) {
    for (Hypersurfel& h : *v)
      h.position[0] = u(rng), h.position[1] = u(rng), h.position[2] = 0.1f * u(rng);
  }
  const SurfelCloud cb{b};
  SurfelKdTree tree(3, cb, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  tree.buildIndex();
  const double side = 0.01;
  const NeighbourGrid ga(a[0].position, sizeof(Hypersurfel), a.size(), side);
  const NeighbourGrid gb(b[0].position, sizeof(Hypersurfel), b.size(), side);
  NeighbourGrid::Candidates cand;
  const float r2 = 0.02f * 0.02f;
  uint32_t ia[4], ib[4];
  float da[4], db[4];
  size_t short_answers = 0;
  for (size_t c = 0; c < ga.cells(); ++c) {
    gb.gather(ga.cell(c), 2, &cand);
    for (size_t g = ga.cell_begin(c); g < ga.cell_begin(c + 1); ++g) {
      const float* p = a[ga.point(g)].position;
      const size_t na = knn_within(tree, p, 4, r2, ia, da);
      const size_t nb = cand.knn_within(p, 4, r2, ib, db);
      ASSERT_EQ(nb, na);
      for (size_t q = 0; q < na; ++q) {
        ASSERT_EQ(ib[q], ia[q]);
        ASSERT_EQ(db[q], da[q]);
      }
      short_answers += na < 4;
    }
  }
  EXPECT_GT(short_answers, 0u);
  EXPECT_EQ(cand.knn_within(a[0].position, 0, r2, nullptr, nullptr), 0u);
  const NeighbourGrid empty(nullptr, sizeof(Point), 0, side);
  empty.gather(NeighbourGrid::Cell{0, 0, 0}, 1, &cand);
  EXPECT_EQ(cand.size(), 0u);
}

}  // namespace
}  // namespace hv
