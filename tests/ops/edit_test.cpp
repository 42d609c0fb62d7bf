// Editing (Sect. 5) on a synthetic capture whose figure is selected by its ground-truth
// label: transform and inverse, time shift against the original frames, delete and paste
// back, clone ids, translation against a moved camera, paste into another store.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>

#include "jobs/job.h"
#include "jobs/src/operator.h"
#include "ops/ops.h"
#include "render/render.h"
#include "tests/support/store_builder.h"
#include "tests/support/synth_store.h"

namespace hv {
namespace {

test::SynthStore& synth() {
  static test::SynthStore* s = new test::SynthStore(test::small_synth(6));
  return *s;
}

class LabelRegion : public Region {
 public:
  explicit LabelRegion(uint32_t label) : label_(label) {}
  bool contains(const Hypersurfel& s) const override { return s.label == label_; }
  bool may_touch(const Bounds4&) const override { return true; }

 private:
  uint32_t label_;
};

std::map<uint64_t, Hypersurfel> by_id(const Store& s) {
  std::map<uint64_t, Hypersurfel> m;
  for (const Hypersurfel& h : test::all_surfels(s))
    EXPECT_TRUE(m.emplace(h.id, h).second) << "duplicate id " << h.id;
  return m;
}

class EditTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::filesystem::copy(synth().store, dir_ / "store", std::filesystem::copy_options::recursive);
    ASSERT_TRUE(
        Store::open(Env::posix(), dir_ / "store", OpenMode::kWriter, 64 << 20, &store_).is_ok());
    SelectStats st;
    ASSERT_TRUE(apply_selection(store_.get(), "figure", LabelRegion(kSynthFigure),
                                SelectMode::kReplace, &st)
                    .is_ok());
    figure_ = st.selected;
    ASSERT_GT(figure_, 5000u);
    before_ = by_id(*store_);
  }
  const Camera& cam(int i) const { return synth().capture.cameras[i].camera; }
  Image render(const Store& s, int frame, const Camera& c, const std::string& selection) {
    uint32_t mask = 0;
    if (!selection.empty()) {
      EXPECT_TRUE(selection_mask(s, selection, &mask).is_ok());
    }
    std::vector<SliceSample> samples;
    EXPECT_TRUE(read_slice(s, Hyperslice::time_range(frame, frame, s.options().grid.fps), mask,
                           &samples, nullptr)
                    .is_ok());
    Image img;
    SplatOptions o;
    o.threads = 1;
    splat_render(samples, c, o, &img, nullptr);
    return img;
  }
  test::ScratchDir dir_{"edit"};
  std::unique_ptr<Store> store_;
  uint64_t figure_ = 0;
  std::map<uint64_t, Hypersurfel> before_;
};

Affine4 some_map(double fps) {
  Affine4 m;
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(0.5, Eigen::Vector3d(0.3, 1, 0.2).normalized()).toRotationMatrix();
  m.A.topLeftCorner<3, 3>() = R * Eigen::Vector3d(1.5, 0.8, -1).asDiagonal();  // with a mirror
  m.b = Eigen::Vector4d(0.4, -0.2, 0.7, 3 / fps);
  return m;
}

TEST_F(EditTest, TransformThenItsInverseGivesBackTheSamples) {
  EditOptions o;
  o.map = some_map(store_->options().grid.fps);
  EditStats st;
  ASSERT_TRUE(edit_selection(store_.get(), "figure", EditAction::kTransform, o, &st).is_ok());
  EXPECT_EQ(st.selected, figure_);
  EXPECT_EQ(st.written, figure_);
  EXPECT_EQ(st.frames_added, 3) << "shifted 3 frames past the last";
  const auto moved = by_id(*store_);
  ASSERT_EQ(moved.size(), before_.size()) << "ids survive the transform";
  o.map = o.map.inverse();
  ASSERT_TRUE(edit_selection(store_.get(), "figure", EditAction::kTransform, o, &st).is_ok());
  const auto back = by_id(*store_);
  ASSERT_EQ(back.size(), before_.size());
  const double tol = 1e-5 * store_->options().grid.cell_size;
  double worst = 0;
  size_t moved_apart = 0;
  for (const auto& [id, a] : before_) {
    const Hypersurfel& b = back.at(id);
    const Hypersurfel& m = moved.at(id);
    for (int k = 0; k < 3; ++k) {
      worst = std::max<double>(worst, std::abs(a.position[k] - b.position[k]));
      ASSERT_NEAR(a.t1[k], b.t1[k], 1e-6) << id;
      ASSERT_NEAR(a.t2[k], b.t2[k], 1e-6) << id;
      ASSERT_NEAR(a.normal[k], b.normal[k], 1e-4) << id;
    }
    ASSERT_EQ(a.t, b.t) << id;
    ASSERT_EQ(std::memcmp(a.colour, b.colour, 3), 0);
    ASSERT_EQ(a.flags, b.flags);
    ASSERT_EQ(a.camera, b.camera);
    ASSERT_EQ(a.label, b.label);
    ASSERT_EQ(a.selection, b.selection);
    if ((a.selection & 1u) == 0) {
      ASSERT_EQ(a, b) << "a sample outside the selection is untouched";
    } else {
      moved_apart += m.position[0] != a.position[0];
      ASSERT_NEAR(m.t, a.t + 3 / store_->options().grid.fps, 1e-6);
    }
  }
  EXPECT_LE(worst, tol);
  EXPECT_EQ(moved_apart, figure_);
  std::printf(
      "transform + inverse: %llu samples, largest position error %.2e scene units (tolerance "
      "%.1e)\n",
      static_cast<unsigned long long>(figure_), worst, tol);
}

TEST_F(EditTest, TimeShiftRendersFrameFAsTheOriginalFrameFMinusK) {
  const int k = 2;
  test::ScratchDir orig_dir("edit-orig");
  std::filesystem::copy(dir_ / "store", orig_dir / "store",
                        std::filesystem::copy_options::recursive);
  std::unique_ptr<Store> orig;
  ASSERT_TRUE(
      Store::open(Env::posix(), orig_dir / "store", OpenMode::kReadOnly, 64 << 20, &orig).is_ok());
  EditOptions o;
  o.map.b[3] = k / store_->options().grid.fps;
  ASSERT_TRUE(edit_selection(store_.get(), "figure", EditAction::kTransform, o, nullptr).is_ok());
  for (int f = k; f < 6 + k; ++f) {
    const Image a = render(*store_, f, cam(1), "figure");
    const Image b = render(*orig, f - k, cam(1), "figure");
    size_t covered = 0;
    for (size_t i = 0; i < a.z.size(); ++i) covered += a.z[i] > 0;
    EXPECT_GT(covered, 500u) << f;
    EXPECT_TRUE(a.rgba == b.rgba && a.z == b.z && a.id == b.id)
        << "frame " << f << " differs from original " << f - k;
  }
  // Frames before the shift hold no figure any more.
  const Image empty = render(*store_, 0, cam(1), "figure");
  EXPECT_EQ(std::count_if(empty.z.begin(), empty.z.end(), [](float z) { return z > 0; }), 0);
}

TEST_F(EditTest, DeleteDropsExactlyTheSelectionAndPasteBringsItBack) {
  // Keep the figure in a clipboard store first (what edit.copy does).
  std::unique_ptr<Store> clip;
  ASSERT_TRUE(
      Store::create(Env::posix(), dir_ / "clip", store_->options(), 16 << 20, &clip).is_ok());
  EditOptions copy;
  copy.replace_all = true;
  EditStats st;
  ASSERT_TRUE(paste_samples(*store_, "figure", clip.get(), copy, &st).is_ok());
  EXPECT_EQ(clip->summary().hypersurfels, figure_);
  ASSERT_TRUE(
      edit_selection(store_.get(), "figure", EditAction::kDelete, EditOptions{}, &st).is_ok());
  EXPECT_EQ(store_->summary().hypersurfels, before_.size() - figure_);
  EXPECT_EQ(store_->selections().at("figure").count, 0u);
  const auto after = by_id(*store_);
  for (const auto& [id, h] : after) ASSERT_EQ(h, before_.at(id)) << "no other sample changes";
  EditOptions paste;
  paste.select_as = "figure";
  ASSERT_TRUE(paste_samples(*clip, "", store_.get(), paste, &st).is_ok());
  EXPECT_EQ(store_->summary().hypersurfels, before_.size());
  EXPECT_EQ(store_->selections().at("figure").count, figure_);
  // The same content (ids and objects aside: pasted samples are new ones, of a new object).
  auto content = [](const std::map<uint64_t, Hypersurfel>& m) {
    std::vector<Hypersurfel> v;
    for (auto [id, h] : m) {
      h.id = 0;
      h.object = 0;
      v.push_back(h);
    }
    std::sort(v.begin(), v.end(), [](const Hypersurfel& a, const Hypersurfel& b) {
      return std::memcmp(&a, &b, sizeof(Hypersurfel)) < 0;
    });
    return v;
  };
  const auto restored = by_id(*store_);
  EXPECT_TRUE(content(restored) == content(before_));
  size_t new_ids = 0;
  for (const auto& [id, h] : restored) new_ids += (id & kIdMadeByEdit) != 0;
  EXPECT_EQ(new_ids, figure_);
}

TEST_F(EditTest, ClonesGetUniqueIdsAndDisjointSelections) {
  EditOptions o;
  o.map.b = Eigen::Vector4d(0.8, 0, 0, 0);
  o.select_as = "clone1";
  ASSERT_TRUE(edit_selection(store_.get(), "figure", EditAction::kClone, o, nullptr).is_ok());
  o.map.b = Eigen::Vector4d(-0.8, 0, 0, 0);
  o.select_as = "clone2";
  ASSERT_TRUE(edit_selection(store_.get(), "figure", EditAction::kClone, o, nullptr).is_ok());
  const auto all = by_id(*store_);  // fails on a duplicate id
  EXPECT_EQ(all.size(), before_.size() + 2 * figure_);
  const auto& t = store_->selections();
  EXPECT_EQ(t.at("figure").count, figure_);
  EXPECT_EQ(t.at("clone1").count, figure_);
  EXPECT_EQ(t.at("clone2").count, figure_);
  const uint32_t f = 1u << t.at("figure").bit, c1 = 1u << t.at("clone1").bit,
                 c2 = 1u << t.at("clone2").bit;
  size_t both = 0;
  for (const auto& [id, h] : all) {
    const int n = ((h.selection & f) != 0) + ((h.selection & c1) != 0) + ((h.selection & c2) != 0);
    both += n > 1;
  }
  EXPECT_EQ(both, 0u);
}

TEST_F(EditTest, TranslateRendersAsTheOriginalSeenFromAnOppositelyMovedCamera) {
  std::unique_ptr<Store> orig_copy;
  test::ScratchDir orig_dir("edit-orig");
  std::filesystem::copy(dir_ / "store", orig_dir / "store",
                        std::filesystem::copy_options::recursive);
  ASSERT_TRUE(
      Store::open(Env::posix(), orig_dir / "store", OpenMode::kReadOnly, 64 << 20, &orig_copy)
          .is_ok());
  const Eigen::Vector3d d(0.3, 0.1, -0.2);
  EditOptions o;
  o.map.b.head<3>() = d;
  ASSERT_TRUE(edit_selection(store_.get(), "figure", EditAction::kTransform, o, nullptr).is_ok());
  Camera moved = cam(0);
  moved.t += moved.R * d;  // world -> camera of x + d equals that of x from a camera moved by -d
  const Image a = render(*store_, 3, cam(0), "figure");
  const Image b = render(*orig_copy, 3, moved, "figure");
  double se = 0;
  size_t n = 0, ca = 0, cb = 0;
  for (size_t i = 0; i < a.z.size(); ++i) {
    ca += a.rgba[4 * i + 3] > 0.5f;
    cb += b.rgba[4 * i + 3] > 0.5f;
    for (int c = 0; c < 4; ++c) {
      const double e = a.rgba[4 * i + c] - b.rgba[4 * i + c];
      se += e * e;
      ++n;
    }
  }
  const double psnr = 10 * std::log10(1.0 / std::max(se / n, 1e-20));
  std::printf("translate vs moved camera: PSNR %.1f dB, coverage %zu vs %zu px\n", psnr, ca, cb);
  EXPECT_GT(ca, 500u);
  EXPECT_GE(psnr, 50.0);
  EXPECT_LE(std::abs(static_cast<double>(ca) - static_cast<double>(cb)), 0.005 * ca);
}

TEST_F(EditTest, PasteIntoAnotherCaptureAddsTheFigureWithNewIdsAndUnitsConverted) {
  SynthOptions so = test::small_synth(6);
  so.seed = 7;
  test::SynthStore other(so);
  std::unique_ptr<Store> dest;
  ASSERT_TRUE(Store::open(Env::posix(), other.store, OpenMode::kWriter, 64 << 20, &dest).is_ok());
  const uint64_t had = dest->summary().hypersurfels;
  EditOptions o;
  o.map.b = Eigen::Vector4d(0.5, 0, 0.2, 0);
  o.select_as = "guest";
  EditStats st;
  ASSERT_TRUE(paste_samples(*store_, "figure", dest.get(), o, &st).is_ok());
  EXPECT_EQ(st.selected, figure_);
  EXPECT_EQ(dest->summary().hypersurfels, had + figure_);
  EXPECT_EQ(dest->selections().at("guest").count, figure_);
  // Where the map puts it: the pasted figure's centroid is the original's moved by b.
  Eigen::Vector3d c0 = Eigen::Vector3d::Zero(), c1 = Eigen::Vector3d::Zero();
  for (const auto& [id, h] : before_) {
    if (h.selection & 1u) c0 += Eigen::Vector3d(h.position[0], h.position[1], h.position[2]);
  }
  const uint32_t g = 1u << dest->selections().at("guest").bit;
  size_t n = 0;
  for (const Hypersurfel& h : test::all_surfels(*dest)) {
    if (!(h.selection & g)) continue;
    ++n;
    EXPECT_TRUE(h.id & kIdMadeByEdit);
    c1 += Eigen::Vector3d(h.position[0], h.position[1], h.position[2]);
  }
  ASSERT_EQ(n, figure_);
  EXPECT_LT((c1 / n - c0 / figure_ - o.map.b.head<3>()).norm(), 1e-4);
}

// Sect. 5 / issue 10: the room's figure pasted into the lounge behind its sofa is hidden
// exactly where the lounge's ground-truth surfaces lie in front of it.
TEST_F(EditTest, AFigurePastedBehindTheSofaIsHiddenWhereTheGroundTruthDepthSaysSo) {
  SynthOptions so = test::small_synth(6);
  so.scene = SynthScene::kLounge;
  test::SynthStore lounge(so);
  std::unique_ptr<Store> dest;
  ASSERT_TRUE(Store::open(Env::posix(), lounge.store, OpenMode::kWriter, 64 << 20, &dest).is_ok());
  EditOptions o;
  o.map.b = Eigen::Vector4d(0.3, 0, -2.15,
                            0);  // from z = -0.6 to just before the back wall, behind the sofa
  o.select_as = "guest";
  ASSERT_TRUE(paste_samples(*store_, "figure", dest.get(), o, nullptr).is_ok());
  const int frame = 3;
  const Camera& c = cam(1);
  const Image guest = render(*dest, frame, c, "guest");  // the pasted figure alone
  const Image all = render(*dest, frame, c, "");
  int hidden = 0, shown = 0, agree = 0, total = 0;
  const Eigen::Matrix3d c_inv = c.R.transpose() * c.K.inverse();
  const Eigen::Vector3d fwd = c.R.row(2).transpose();
  for (int y = 0; y < c.height; ++y) {
    for (int x = 0; x < c.width; ++x) {
      const size_t i = static_cast<size_t>(y) * c.width + x;
      if (!(guest.z[i] > 0) || guest.rgba[4 * i + 3] < 0.9f) continue;
      // The lounge's own surface along this pixel's ray, from the scene itself.
      const Eigen::Vector3d d = (c_inv * Eigen::Vector3d(x, c.v_of_row(y), 1)).normalized();
      const Eigen::Vector3d o3 = c.centre();
      double dist = 0, n[3], alb[3];
      if (synth_trace(frame / so.fps, o3.data(), d.data(), &dist, n, alb, SynthScene::kLounge) ==
          kSynthNone)
        continue;
      const double gt = dist * d.dot(fwd);  // camera z
      const bool behind = guest.z[i] > gt * 1.05, in_front = guest.z[i] < gt * 0.95;
      if (!behind && !in_front) continue;  // too close to call
      ++total;
      (behind ? hidden : shown) += 1;
      agree += (all.id[i] == kSynthFigure) == in_front;
    }
  }
  std::printf(
      "pasted figure behind the sofa: %d pixels hidden by ground truth, %d shown; the render "
      "agrees on %.4f\n",
      hidden, shown, total ? static_cast<double>(agree) / total : 0.0);
  EXPECT_GT(hidden, 100) << "the sofa must hide part of the figure for the test to mean anything";
  EXPECT_GT(shown, 100);
  EXPECT_GE(static_cast<double>(agree) / total, 0.97);
}

TEST_F(EditTest, AnimatedCloneFollowsAnotherSelectionsPathAndSpins) {
  SelectStats ss;
  ASSERT_TRUE(
      apply_selection(store_.get(), "ball", LabelRegion(kSynthBall), SelectMode::kReplace, &ss)
          .is_ok());
  std::map<int64_t, Eigen::Vector3d> fig, ball;
  ASSERT_TRUE(selection_centroids(*store_, "figure", &fig).is_ok());
  ASSERT_TRUE(selection_centroids(*store_, "ball", &ball).is_ok());
  ASSERT_EQ(fig.size(), 6u);
  // The ball's clone rides on the walking figure's centroid, raised 1 m, spinning 30 degrees a
  // frame.
  EditOptions o;
  o.select_as = "rider";
  o.animate = [&](int64_t g) {
    const Eigen::Vector3d t = fig.at(g) - ball.at(g) + Eigen::Vector3d(0, 1, 0);
    const Eigen::Matrix3d R =
        Eigen::AngleAxisd(g * 30 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
    const Eigen::Vector3d c = ball.at(g);
    Affine4 a;
    a.A.topLeftCorner<3, 3>() = R;
    a.b.head<3>() = c - R * c + t;
    return a;
  };
  ASSERT_TRUE(edit_selection(store_.get(), "ball", EditAction::kClone, o, nullptr).is_ok());
  std::map<int64_t, Eigen::Vector3d> rider;
  ASSERT_TRUE(selection_centroids(*store_, "rider", &rider).is_ok());
  ASSERT_EQ(rider.size(), fig.size());
  double worst = 0;
  for (const auto& [f, c] : rider)
    worst = std::max(worst, (c - fig.at(f) - Eigen::Vector3d(0, 1, 0)).norm());
  std::printf("animated clone: centroid off the followed path by at most %.2e scene units\n",
              worst);
  EXPECT_LT(worst, 1e-4);
  EXPECT_EQ(store_->selections().at("rider").count, ss.selected);
  // Its transformation attribute follows the animation: each frame's copies are an object
  // whose to-capture map takes them back onto the ball as captured at that frame.
  uint32_t mask = 0;
  ASSERT_TRUE(selection_mask(*store_, "rider", &mask).is_ok());
  std::set<uint32_t> seen;
  double off = 0;
  for (const auto& [f, c] : rider) {
    std::vector<SliceSample> v;
    ASSERT_TRUE(read_slice(*store_, Hyperslice::time_range(f, f, 25), mask, &v, nullptr).is_ok());
    ASSERT_FALSE(v.empty());
    std::set<uint32_t> here;
    Eigen::Vector3d back = Eigen::Vector3d::Zero();
    for (const SliceSample& s : v) {
      here.insert(s.object);
      const Eigen::Matrix4d& m = store_->objects().at(s.object);
      back += (m * Eigen::Vector4d(s.position[0], s.position[1], s.position[2], 1)).head<3>();
    }
    EXPECT_EQ(here.size(), 1u) << "one object a frame";
    seen.insert(here.begin(), here.end());
    off = std::max(off, (back / static_cast<double>(v.size()) - ball.at(f)).norm());
  }
  EXPECT_EQ(seen.size(), rider.size()) << "a new object for every frame of the animation";
  EXPECT_LT(off, 1e-4) << "mapped back, the clone sits where the ball was captured";
}

double psnr(const Image& a, const Image& b) {
  double se = 0;
  size_t n = 0;
  for (size_t i = 0; i < a.rgba.size(); ++i) {
    const double e = a.rgba[i] - b.rgba[i];
    se += e * e;
    ++n;
  }
  return 10 * std::log10(1.0 / std::max(se / n, 1e-20));
}

// Sect. 6: a rotated object keeps its capture orientation for view-dependent texturing,
// so it renders as the original seen from the camera rotated the other way.
TEST_F(EditTest, RotatedObjectIsTexturedByItsOriginalOrientation) {
  test::ScratchDir orig_dir("edit-orig");
  std::filesystem::copy(dir_ / "store", orig_dir / "store",
                        std::filesystem::copy_options::recursive);
  std::unique_ptr<Store> orig;
  ASSERT_TRUE(
      Store::open(Env::posix(), orig_dir / "store", OpenMode::kReadOnly, 64 << 20, &orig).is_ok());
  std::map<int64_t, Eigen::Vector3d> c;
  ASSERT_TRUE(selection_centroids(*store_, "figure", &c).is_ok());
  const Eigen::Vector3d pivot = c.at(3);
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(M_PI * 0.6, Eigen::Vector3d::UnitY()).toRotationMatrix();
  EditOptions o;
  o.map.A.topLeftCorner<3, 3>() = R;
  o.map.b.head<3>() = pivot - R * pivot;
  ASSERT_TRUE(edit_selection(store_.get(), "figure", EditAction::kTransform, o, nullptr).is_ok());
  ASSERT_EQ(store_->objects().size(), 2u) << "one object made by the edit";
  Camera view = cam(1);
  Camera turned = view;  // sees the original as `view` sees the rotated figure
  turned.R = view.R * R;
  turned.t = view.R * (pivot - R * pivot) + view.t;
  auto render_vdt = [&](const Store& s, const Camera& camera, bool objects) {
    uint32_t mask = 0;
    EXPECT_TRUE(selection_mask(s, "figure", &mask).is_ok());
    std::vector<SliceSample> samples;
    EXPECT_TRUE(read_slice(s, Hyperslice::time_range(3, 3, 25), mask, &samples, nullptr).is_ok());
    SplatOptions so;
    so.threads = 1;
    for (const auto& cc : synth().capture.cameras) so.camera_centres.push_back(cc.camera.centre());
    if (objects) so.object_to_capture = s.objects();
    Image img;
    splat_render(samples, camera, so, &img, nullptr);
    return img;
  };
  const Image want = render_vdt(*orig, turned, true);
  const double with = psnr(render_vdt(*store_, view, true), want);
  const double without = psnr(render_vdt(*store_, view, false), want);
  std::printf(
      "rotated object vs original from the turned camera, view-dependent: %.1f dB with its "
      "transformation "
      "attribute, %.1f dB without\n",
      with, without);
  EXPECT_GE(with, 45.0);
  EXPECT_GT(with, without + 3.0);
}

// The same through a job step (edit.clone with follow and linear keyframes).
TEST_F(EditTest, JobCloneStepFollowsWithKeyframedOffsets) {
  SelectStats ss;
  ASSERT_TRUE(
      apply_selection(store_.get(), "ball", LabelRegion(kSynthBall), SelectMode::kReplace, &ss)
          .is_ok());
  test::write_text(dir_ / "job.toml", "[job]\nstore = \"" + dir_ / "store" +
                                          "\"\n\n[[step]]\nop = \"edit.clone\"\n"
                                          "selection = \"figure\"\nselect_as = \"rider\"\nfollow = "
                                          "\"ball\"\ninterpolation = \"linear\"\n"
                                          "keyframes = [1, 0, 0.5, 0, 0,  5, 0.8, 0.5, 0, 0]\n");
  Job job;
  ASSERT_TRUE(parse_job(dir_ / "job.toml", {}, &job).is_ok());
  WriteContext ctx;
  ctx.store = store_.get();
  ctx.mem_bytes = 64 << 20;
  StepReport rep;
  ASSERT_TRUE(find_operator_impl("edit.clone")->write_store(job.steps[0], ctx, &rep).is_ok());
  std::map<int64_t, Eigen::Vector3d> ball, rider;
  ASSERT_TRUE(selection_centroids(*store_, "ball", &ball).is_ok());
  ASSERT_TRUE(selection_centroids(*store_, "rider", &rider).is_ok());
  ASSERT_EQ(rider.size(), 6u);
  for (const auto& [f, c] : rider) {
    const double u = std::clamp((f - 1) / 4.0, 0.0, 1.0);  // held before frame 1 and after 5
    EXPECT_LT((c - ball.at(f) - Eigen::Vector3d(0.8 * u, 0.5, 0)).norm(), 1e-4) << "frame " << f;
  }
}

}  // namespace
}  // namespace hv
