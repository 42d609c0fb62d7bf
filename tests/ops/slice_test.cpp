// Hyperslicing (Sect. 3.1): time slices, thick slices, oblique x-t slices, covariances.
#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <Eigen/Geometry>
#include <cstdio>
#include <cstring>
#include <random>

#include "ops/ops.h"
#include "tests/support/store_builder.h"
#include "tests/support/synth_store.h"

namespace hv {
namespace {

test::SynthStore& synth() {
  static test::SynthStore* s = new test::SynthStore(test::small_synth(6));
  return *s;
}

std::unique_ptr<Store> open_store(const std::string& path) {
  std::unique_ptr<Store> s;
  EXPECT_TRUE(Store::open(Env::posix(), path, OpenMode::kReadOnly, 256 << 20, &s).is_ok());
  return s;
}

std::vector<Hypersurfel> frames_of(const Store& s, int first, int last) {
  std::vector<Hypersurfel> out;
  const double fps = s.options().grid.fps;
  for (const Hypersurfel& h : test::all_surfels(s)) {
    const int f = static_cast<int>(std::lround(h.t * fps));
    if (f >= first && f <= last) out.push_back(h);
  }
  return out;
}

TEST(Slice, TimeSliceAtFrameReturnsExactlyThatFramesSamples) {
  auto store = open_store(synth().store);
  for (int f : {0, 3, 5}) {
    std::vector<Hypersurfel> got;
    SliceStats st;
    ASSERT_TRUE(read_slice_surfels(*store, Hyperslice::time_range(f, f, store->options().grid.fps),
                                   &got, &st)
                    .is_ok());
    const auto want = frames_of(*store, f, f);
    ASSERT_GT(want.size(), 1000u);
    ASSERT_EQ(got.size(), want.size()) << "frame " << f;
    for (size_t i = 0; i < got.size(); ++i) ASSERT_EQ(got[i], want[i]) << i;
  }
}

TEST(Slice, ThickSliceIsTheUnionOfItsFrames) {
  auto store = open_store(synth().store);
  std::vector<Hypersurfel> got;
  ASSERT_TRUE(read_slice_surfels(*store, Hyperslice::time_range(1, 3, store->options().grid.fps),
                                 &got, nullptr)
                  .is_ok());
  size_t sum = 0;
  for (int f = 1; f <= 3; ++f) sum += frames_of(*store, f, f).size();
  EXPECT_EQ(got.size(), sum);
  EXPECT_EQ(got.size(), frames_of(*store, 1, 3).size());
}

TEST(Slice, OnlyTilesMeetingTheSlabAreRead) {
  auto store = open_store(synth().store);
  // A thin spatial slab x = 0.25 +- 0.01 at all times meets few tiles.
  auto slab = Hyperslice::hyperplane(Eigen::Vector4d(1, 0, 0, 0), 0.25, 0.01, 1.0);
  ASSERT_TRUE(slab.is_ok());
  std::vector<Hypersurfel> got;
  SliceStats st;
  ASSERT_TRUE(read_slice_surfels(*store, slab.value(), &got, &st).is_ok());
  EXPECT_LT(st.tiles_read * 4, st.tiles_total) << st.tiles_read << " of " << st.tiles_total;
  size_t want = 0;
  for (const Hypersurfel& h : test::all_surfels(*store))
    want += std::abs(h.position[0] - 0.25f) <= 0.01f;
  EXPECT_EQ(got.size(), want) << "culling must not lose samples";
  EXPECT_GT(want, 0u);
}

bool same_sample(const SliceSample& a, const SliceSample& b) {
  return std::memcmp(a.position, b.position, sizeof a.position) == 0 &&
         std::memcmp(a.cov, b.cov, sizeof a.cov) == 0 &&
         std::memcmp(a.normal, b.normal, sizeof a.normal) == 0 &&
         std::memcmp(a.colour, b.colour, 3) == 0 && a.flags == b.flags && a.camera == b.camera &&
         a.label == b.label && a.selection == b.selection && a.object == b.object &&
         std::memcmp(&a.time, &b.time, 4) == 0;
}

// A time slice of tiles the cache does not hold whole reads only the blocks of its
// frames (writers lay a tile out a block a frame), and gives what the whole tiles give,
// in the same order.
TEST(Slice, ATimeSliceOfUncachedTilesReadsOnlyItsFramesBlocksAndTheSameSamples) {
  auto blocks = open_store(synth().store);
  auto whole = open_store(synth().store);
  for (const TileKey& k : whole->tile_keys()) {
    TileCache::Handle h;
    ASSERT_TRUE(whole->read_tile(k, &h).is_ok());
  }
  const double fps = blocks->options().grid.fps;
  for (int f : {0, 4}) {
    std::vector<SliceSample> a, b;
    SliceStats sa, sb;
    ASSERT_TRUE(read_slice(*blocks, Hyperslice::time_range(f, f, fps), 0, &a, &sa).is_ok());
    ASSERT_TRUE(read_slice(*whole, Hyperslice::time_range(f, f, fps), 0, &b, &sb).is_ok());
    std::printf("frame %d: %llu blocks, %llu bytes read, against %llu and %llu for whole tiles\n",
                f, static_cast<unsigned long long>(sa.blocks_read),
                static_cast<unsigned long long>(sa.bytes_read),
                static_cast<unsigned long long>(sb.blocks_read),
                static_cast<unsigned long long>(sb.bytes_read));
    EXPECT_EQ(sa.tiles_read, sb.tiles_read);
    EXPECT_LT(sa.bytes_read * 4, sb.bytes_read)
        << "6 frames a tile: a frame's blocks are about a sixth";
    EXPECT_EQ(sa.samples_kept, sb.samples_kept);
    ASSERT_EQ(a.size(), b.size());
    ASSERT_GT(a.size(), 1000u);
    for (size_t i = 0; i < a.size(); ++i)
      ASSERT_TRUE(same_sample(a[i], b[i])) << "frame " << f << ", sample " << i;
  }
  // Read again, the blocks come from the cache.
  const size_t hits = blocks->cache().hits();
  std::vector<SliceSample> again;
  ASSERT_TRUE(read_slice(*blocks, Hyperslice::time_range(4, 4, fps), 0, &again, nullptr).is_ok());
  EXPECT_GT(blocks->cache().hits(), hits);
}

// A slice's tiles and blocks are read and decoded in parallel, in batches of
// kSliceReadBatchBytes, and visited in order: cold, at one thread and at two, a frame, a
// thick slice over every frame (several batches) and an oblique slice (whole tiles) give
// the same samples in the same order.
TEST(Slice, AColdAndAWarmSliceAreTheSameAtOneAndTwoThreads) {
  const double fps = 25;
  // Each slice read twice: cold (a fresh cache), then warm (every tile or block a hit).
  auto read_all = [&](int threads, std::vector<std::vector<SliceSample>>* out) {
    auto s = open_store(synth().store);
    auto oblique = Hyperslice::hyperplane(Eigen::Vector4d(0.3, -0.5, 0.2, 0.8), 0.1, 1.0, 1.0);
    ASSERT_TRUE(oblique.is_ok());
    const Hyperslice slices[] = {Hyperslice::time_range(2, 2, fps),
                                 Hyperslice::time_range(0, 5, fps), oblique.value()};
    tbb::task_arena arena(threads);
    arena.execute([&] {
      for (const Hyperslice& h : slices) {
        out->emplace_back();
        ASSERT_TRUE(read_slice(*s, h, 0, &out->back(), nullptr).is_ok());
        std::vector<SliceSample> warm(3);  // appended to, after what it holds
        const uint64_t hits = s->cache().hits();
        ASSERT_TRUE(read_slice(*s, h, 0, &warm, nullptr).is_ok());
        EXPECT_GT(s->cache().hits(), hits) << "the second read is served by the cache";
        ASSERT_EQ(warm.size(), out->back().size() + 3);
        for (size_t i = 0; i < out->back().size(); ++i)
          ASSERT_TRUE(same_sample(warm[3 + i], out->back()[i])) << "warm sample " << i;
      }
    });
  };
  std::vector<std::vector<SliceSample>> one, two;
  read_all(1, &one);
  read_all(2, &two);
  ASSERT_EQ(one.size(), 3u);
  ASSERT_EQ(two.size(), 3u);
  EXPECT_GT(one[1].size() * sizeof(Hypersurfel), 2 * kSliceReadBatchBytes)
      << "the thick slice spans several batches";
  for (size_t k = 0; k < one.size(); ++k) {
    ASSERT_GT(one[k].size(), 1000u) << "slice " << k;
    ASSERT_EQ(one[k].size(), two[k].size()) << "slice " << k;
    for (size_t i = 0; i < one[k].size(); ++i)
      ASSERT_TRUE(same_sample(one[k][i], two[k][i])) << "slice " << k << ", sample " << i;
  }
}

// A point moving at constant velocity through the plane z = 0 traces a line in the
// x-t slice: p' = (x, y, s t), and x - v t is constant along it.
TEST(Slice, ObliqueXtSliceShowsAMovingObjectsTrajectory) {
  auto env = new_mem_env();
  std::unique_ptr<Store> s;
  StoreOptions so = test::small_options();
  ASSERT_TRUE(Store::create(env.get(), "/xt", so, 8 << 20, &s).is_ok());
  ASSERT_TRUE(s->begin_txn("test", "{}").is_ok());
  const double v = 0.8, x0 = -0.4, fps = so.grid.fps;
  for (int f = 0; f < 20; ++f) {
    std::vector<Hypersurfel> pts;
    for (int k = 0; k < 50; ++k) {  // a small blob on the trajectory, and a static wall
      Hypersurfel h{};
      h.position[0] = static_cast<float>(x0 + v * f / fps + 0.001 * (k % 5));
      h.position[1] = static_cast<float>(0.01 * (k / 5));
      h.position[2] = 0.0f;
      h.t = static_cast<float>(f / fps);
      h.t1[0] = 0.002f;
      h.t2[1] = 0.002f;
      derive_normal(&h);
      pts.push_back(h);
      Hypersurfel w = h;
      w.position[0] = 1.2f;
      w.position[2] = static_cast<float>(0.3 + 0.001 * k);  // off the slice plane
      pts.push_back(w);
    }
    std::map<TileKey, std::vector<Hypersurfel>> bins;
    for (const Hypersurfel& h : pts) bins[s->options().grid.key_of(h.position, h.t)].push_back(h);
    for (auto& [k, b] : bins)
      ASSERT_TRUE(s->append_block(encode_tile_block(s->options().grid, TileCodec::kZstd, 1, k,
                                                    b.data(), b.size()))
                      .is_ok());
    ASSERT_TRUE(s->checkpoint({f}, "{}").is_ok());
  }
  ASSERT_TRUE(s->commit_txn().is_ok());
  const double time_scale = 2.0;
  auto xt = Hyperslice::hyperplane(Eigen::Vector4d(0, 0, 1, 0), 0.0, 0.01, time_scale);
  ASSERT_TRUE(xt.is_ok());
  std::vector<SliceSample> got;
  ASSERT_TRUE(read_slice(*s, xt.value(), 0, &got, nullptr).is_ok());
  ASSERT_EQ(got.size(), 20u * 50) << "the wall lies off the plane";
  double worst = 0;
  for (const SliceSample& p : got) {
    // p' = (x, y, s t): the trajectory x = x0 + v t.
    const double t = p.position[2] / time_scale;
    EXPECT_NEAR(t, p.time, 1e-5);
    worst = std::max(worst, std::abs(p.position[0] - (x0 + v * t)));
  }
  EXPECT_LT(worst, 0.005) << "all samples lie on the line x = x0 + v t";
}

TEST(Slice, ScreenLineSliceContainsTheCameraAndBothRays) {
  Camera cam;
  cam.width = 320;
  cam.height = 240;
  cam.K << 300, 0, 159.5, 0, 300, 119.5, 0, 0, 1;
  cam.R = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()).toRotationMatrix();
  cam.t = Eigen::Vector3d(0.2, -1.0, 3.0);
  const Eigen::Vector2d a(20, 100), b(300, 140);
  auto h = Hyperslice::from_screen_line(cam, a, b, 0.02, 1.0);
  ASSERT_TRUE(h.is_ok());
  const Hyperslice& s = h.value();
  const Eigen::Vector3d n = s.n.head<3>();
  EXPECT_NEAR(s.n[3], 0.0, 1e-12) << "t1 lies in the image plane: a spatial normal";
  for (const Eigen::Vector2d& q : {a, b, Eigen::Vector2d(0.5 * (a + b))}) {
    const Eigen::Vector3d x = cam.centre() + 4.0 * cam.ray(q.x(), q.y());
    EXPECT_NEAR(n.dot(x), s.d, 1e-9) << "points on the drawn line's rays lie in the slice";
  }
  EXPECT_LT((s.R * s.R.transpose() - Eigen::Matrix4d::Identity()).norm(), 1e-9)
      << "R is a rotation";
  EXPECT_EQ(s.R.row(2), Eigen::RowVector4d(0, 0, 0, 1)) << "t4: time is the third slice axis";
  EXPECT_FALSE(Hyperslice::from_screen_line(cam, a, a, 0.02, 1.0).is_ok());
}

// V' = P R V R^T P^T against the covariance of Monte-Carlo samples of the 4D Gaussian.
TEST(Slice, CovarianceProjectionMatchesMonteCarlo) {
  Hypersurfel h{};
  const float t1[3] = {0.03f, 0.01f, -0.02f}, t2[3] = {-0.01f, 0.025f, 0.005f};
  std::copy(t1, t1 + 3, h.t1);
  std::copy(t2, t2 + 3, h.t2);
  h.position[0] = 0.3f;
  h.t = 0.5f;
  const double dt = 1.0 / 25, s = 0.7;
  auto slice = Hyperslice::hyperplane(Eigen::Vector4d(0.3, -0.5, 0.2, 0.8), 0.1, 1.0, s);
  ASSERT_TRUE(slice.is_ok());
  SliceSample out;
  slice.value().project(h, dt, &out);
  std::mt19937 rng(5);
  std::normal_distribution<double> g;
  const int n = 400000;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  std::vector<Eigen::Vector3d> pts(n);
  for (int i = 0; i < n; ++i) {
    const double a = g(rng), b = g(rng), c = g(rng);
    Hypersurfel x = h;
    for (int k = 0; k < 3; ++k)
      x.position[k] = static_cast<float>(h.position[k] + a * t1[k] + b * t2[k]);
    x.t = static_cast<float>(h.t + c * dt);
    SliceSample p;
    slice.value().project(x, dt, &p);
    pts[i] = Eigen::Vector3d(p.position[0], p.position[1], p.position[2]);
    mean += pts[i];
  }
  mean /= n;
  for (const auto& p : pts) cov += (p - mean) * (p - mean).transpose();
  cov /= n - 1;
  Eigen::Matrix3d v;
  v << out.cov[0], out.cov[1], out.cov[2], out.cov[1], out.cov[3], out.cov[4], out.cov[2],
      out.cov[4], out.cov[5];
  EXPECT_LT((cov - v).norm() / v.norm(), 0.02) << "analytic\n" << v << "\nMonte Carlo\n" << cov;
  EXPECT_LT((mean - Eigen::Vector3d(out.position[0], out.position[1], out.position[2])).norm(),
            1e-3);
}

}  // namespace
}  // namespace hv
