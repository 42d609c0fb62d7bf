// Basic selection tools (Sect. 4.1) against brute force: marquee/lasso extruded through
// a camera, spheres by kd-tree, the four modes, persistence in the store.
#include <gtest/gtest.h>

#include <filesystem>
#include <random>

#include "ops/ops.h"
#include "tests/support/store_builder.h"
#include "tests/support/synth_store.h"

namespace hv {
namespace {

test::SynthStore& synth() {
  static test::SynthStore* s = new test::SynthStore(test::small_synth(4));
  return *s;
}

class SelectTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::filesystem::copy(synth().store, dir_ / "store", std::filesystem::copy_options::recursive);
    ASSERT_TRUE(
        Store::open(Env::posix(), dir_ / "store", OpenMode::kWriter, 64 << 20, &store_).is_ok());
  }
  // The selection bit of every sample, in store order.
  std::vector<bool> bits(const std::string& name) {
    uint32_t mask = 0;
    EXPECT_TRUE(selection_mask(*store_, name, &mask).is_ok());
    std::vector<bool> out;
    for (const Hypersurfel& h : test::all_surfels(*store_))
      out.push_back((h.selection & mask) != 0);
    return out;
  }
  std::vector<bool> truth(const Region& r) {
    std::vector<bool> out;
    for (const Hypersurfel& h : test::all_surfels(*store_)) out.push_back(r.contains(h));
    return out;
  }
  const Camera& cam(int i) const { return synth().capture.cameras[i].camera; }
  test::ScratchDir dir_{"select"};
  std::unique_ptr<Store> store_;
};

TEST_F(SelectTest, MarqueeSelectsEverySampleProjectingIntoItHiddenOnesToo) {
  const ScreenRegion m = ScreenRegion::marquee(cam(0), 40, 20, 100, 110, 1, 2, 25);
  SelectStats st;
  ASSERT_TRUE(apply_selection(store_.get(), "m", m, SelectMode::kReplace, &st).is_ok());
  const auto got = bits("m");
  size_t n = 0, by_other_cams = 0;
  const auto all = test::all_surfels(*store_);
  for (size_t i = 0; i < all.size(); ++i) {
    double u, v, z;
    const bool in_rect =
        cam(0).project(Eigen::Vector3d(all[i].position[0], all[i].position[1], all[i].position[2]),
                       &u, &v, &z) &&
        u >= 40 && u <= 100 && v >= 20 && v <= 110;
    const int f = static_cast<int>(std::lround(all[i].t * 25));
    ASSERT_EQ(got[i], in_rect && f >= 1 && f <= 2) << i;
    n += got[i];
    by_other_cams += got[i] && all[i].camera != 0;
  }
  EXPECT_GT(n, 1000u);
  EXPECT_GT(by_other_cams, 100u) << "surfaces cam0 does not see (hidden) are selected too";
  EXPECT_EQ(store_->selections().at("m").count, n);
}

TEST_F(SelectTest, ModesCombineLikeSetOperations) {
  const ScreenRegion a = ScreenRegion::marquee(cam(1), 10, 10, 90, 90, 0, 3, 25);
  const ScreenRegion b(cam(1), {{50, 40}, {150, 60}, {100, 115}}, 0, 3, 25);  // a lasso
  const auto ta = truth(a), tb = truth(b);
  auto expect = [&](auto op, const char* what) {
    const auto got = bits("s");
    size_t n = 0;
    for (size_t i = 0; i < got.size(); ++i) {
      ASSERT_EQ(got[i], op(ta[i], tb[i])) << what << " " << i;
      n += got[i];
    }
    EXPECT_EQ(store_->selections().at("s").count, n) << what;
  };
  ASSERT_TRUE(apply_selection(store_.get(), "s", a, SelectMode::kReplace, nullptr).is_ok());
  ASSERT_TRUE(apply_selection(store_.get(), "s", b, SelectMode::kAdd, nullptr).is_ok());
  expect([](bool x, bool y) { return x || y; }, "add");
  ASSERT_TRUE(apply_selection(store_.get(), "s", b, SelectMode::kDifference, nullptr).is_ok());
  expect([](bool x, bool y) { return x && !y; }, "difference");
  ASSERT_TRUE(apply_selection(store_.get(), "s", a, SelectMode::kReplace, nullptr).is_ok());
  ASSERT_TRUE(apply_selection(store_.get(), "s", b, SelectMode::kIntersection, nullptr).is_ok());
  expect([](bool x, bool y) { return x && y; }, "intersection");
  ASSERT_TRUE(apply_selection(store_.get(), "s", b, SelectMode::kReplace, nullptr).is_ok());
  expect([](bool, bool y) { return y; }, "replace");
}

TEST_F(SelectTest, SpheresByKdTreeEqualBruteForceAndTouchFewTiles) {
  const auto all = test::all_surfels(*store_);
  // Dabs on two samples of frame 2.
  std::vector<BrushDab> dabs;
  for (const Hypersurfel& h : all) {
    if (std::lround(h.t * 25) == 2 && dabs.size() < 2 &&
        (dabs.empty() || std::abs(h.position[0] - dabs[0].centre.x()) > 1.0)) {
      dabs.push_back(BrushDab{Eigen::Vector3d(h.position[0], h.position[1], h.position[2]), 2});
    }
  }
  ASSERT_EQ(dabs.size(), 2u);
  const SphereRegion r(dabs, 0.25, 25);
  SelectStats st;
  ASSERT_TRUE(apply_selection(store_.get(), "b", r, SelectMode::kAdd, &st).is_ok());
  const auto got = bits("b"), want = truth(r);
  EXPECT_EQ(got, want);
  const size_t n = std::count(got.begin(), got.end(), true);
  EXPECT_GT(n, 50u);
  EXPECT_LT(st.tiles_rewritten * 10, store_->tile_keys().size())
      << "only the tiles under the brush are rewritten";
  for (size_t i = 0; i < all.size(); ++i) {
    if (!got[i]) continue;
    const Eigen::Vector3d p(all[i].position[0], all[i].position[1], all[i].position[2]);
    EXPECT_LE(std::min((p - dabs[0].centre).norm(), (p - dabs[1].centre).norm()), 0.25 + 1e-6);
  }
}

TEST_F(SelectTest, SelectionsPersistAndLeaveOtherAttributesBitExact) {
  const auto before = test::all_surfels(*store_);
  ASSERT_TRUE(apply_selection(store_.get(), "x",
                              ScreenRegion::marquee(cam(2), 0, 0, 80, 60, 0, 3, 25),
                              SelectMode::kReplace, nullptr)
                  .is_ok());
  ASSERT_TRUE(apply_selection(store_.get(), "y",
                              ScreenRegion::marquee(cam(2), 60, 40, 150, 110, 0, 3, 25),
                              SelectMode::kReplace, nullptr)
                  .is_ok());
  store_.reset();
  ASSERT_TRUE(
      Store::open(Env::posix(), dir_ / "store", OpenMode::kReadOnly, 64 << 20, &store_).is_ok());
  ASSERT_EQ(store_->selections().size(), 2u);
  EXPECT_NE(store_->selections().at("x").bit, store_->selections().at("y").bit);
  const auto after = test::all_surfels(*store_);
  ASSERT_EQ(after.size(), before.size());
  std::multiset<std::string> a, b;  // tiles keep their content; only selection bits change
  for (size_t i = 0; i < after.size(); ++i) {
    Hypersurfel x = after[i], y = before[i];
    x.selection = y.selection = 0;
    ASSERT_EQ(x, y) << i;
  }
  uint32_t mask;
  EXPECT_FALSE(selection_mask(*store_, "nope", &mask).is_ok());
}

// A sample's stroke is that of the first dab, in input order, of its frame whose sphere
// holds it: the dab grid (cells of side 2 r) must give what a scan of every dab gives,
// on sphere boundaries and cell edges too.
TEST(SphereRegionTest, StrokeOfIsTheFirstDabHoldingTheSampleAsAScanFindsIt) {
  const double r = 0.125, fps = 25;  // cells of side 0.25: boundaries below are exact in float
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<BrushDab> dabs;
  for (int i = 0; i < 300; ++i) {
    dabs.push_back(BrushDab{Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.6, i % 3, i % 7});
  }
  for (int i = -3; i <= 3; ++i) {  // spheres whose surface lies on cell boundaries
    dabs.push_back(BrushDab{Eigen::Vector3d(i, -i, 2 * i) * 0.125, (i + 3) % 3, 7});
  }
  const SphereRegion region(dabs, r, fps);
  auto scan = [&](const Hypersurfel& h) {
    const int frame = static_cast<int>(std::lround(h.t * fps));
    const Eigen::Vector3d p(h.position[0], h.position[1], h.position[2]);
    for (const BrushDab& d : dabs) {
      if (d.frame == frame && (p - d.centre).squaredNorm() <= r * r) return d.stroke;
    }
    return -1;
  };
  std::vector<Hypersurfel> samples;
  auto add = [&](const Eigen::Vector3d& p, int frame) {
    Hypersurfel h{};
    for (int a = 0; a < 3; ++a) h.position[a] = static_cast<float>(p[a]);
    h.t = static_cast<float>(frame / fps);
    samples.push_back(h);
  };
  for (int i = 0; i < 20000; ++i) add(Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.7, i % 4);
  for (const BrushDab& d : dabs) {  // on and just inside each sphere, along every axis
    for (int a = 0; a < 3; ++a) {
      for (double s : {-r, r, -r * (1 - 1e-7), r * (1 - 1e-7)})
        add(d.centre + Eigen::Vector3d::Unit(a) * s, d.frame);
    }
  }
  add(Eigen::Vector3d(std::nan(""), 0, 0), 1);
  int held = 0;
  for (const Hypersurfel& h : samples) {
    const int want = scan(h);
    ASSERT_EQ(region.stroke_of(h), want)
        << h.position[0] << " " << h.position[1] << " " << h.position[2] << " t " << h.t;
    held += want >= 0;
  }
  EXPECT_GT(held, 3000) << "the samples meet the dabs";
  EXPECT_LT(held, static_cast<int>(samples.size()) - 3000) << "and miss them";
}

}  // namespace
}  // namespace hv
