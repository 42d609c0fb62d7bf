// 4D graph-cut object selection against ground truth (Sect. 4.2-4.4): IoU of the figure
// from four strokes on noisy synthetic footage, beside a colour-only GMM baseline.
#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <map>
#include <random>
#include <unordered_set>

#include "ops/ops.h"
#include "tests/support/synth_store.h"

namespace hv {
namespace {

test::SynthStore& scene() {
  static test::SynthStore* s = [] {
    SynthOptions o;  // default noise: depth, colour and holes
    o.cameras = 4;
    o.width = 320;
    o.height = 240;
    o.frames = 4;
    return new test::SynthStore(o);
  }();
  return *s;
}

struct Strokes {
  std::unique_ptr<ScreenRegion> roi;
  std::unique_ptr<BoxRegion> roi_box;
  const Region& region() const { return roi_box ? static_cast<const Region&>(*roi_box) : *roi; }
  std::unique_ptr<SphereRegion> object, background;
  GraphCutOptions options;
};

// ROI (green): a box around the figure's path over frames 0-3, grown by 15 cm (a marquee
// extruded through a camera would also take in the wall and the table behind it, which
// four strokes cannot all paint). Four strokes, placed from ground truth where a user
// would paint them (see below). `roi` (the marquee) is kept for the error tests.
Strokes make_strokes(const Store& store, const Capture& cap, int last_frame) {
  Strokes s;
  double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
  for (int f = 0; f <= std::min(last_frame, 3); ++f) {
    FrameImages img;
    EXPECT_TRUE(load_camera_frame(cap, 1, f, &img).is_ok());
    for (size_t i = 0; i < img.ids.size(); ++i) {
      if (img.ids[i] != kSynthFigure) continue;
      x0 = std::min<double>(x0, i % img.width);
      x1 = std::max<double>(x1, i % img.width);
      y0 = std::min<double>(y0, i / img.width);
      y1 = std::max<double>(y1, i / img.width);
    }
  }
  s.roi = std::make_unique<ScreenRegion>(ScreenRegion::marquee(
      cap.cameras[1].camera, x0 - 12, y0 - 12, x1 + 12, y1 + 12, 0, last_frame, cap.fps));
  {
    Eigen::Vector3d lo(1e9, 1e9, 1e9), hi(-1e9, -1e9, -1e9);
    for (int f = 0; f <= last_frame; ++f) {
      std::vector<Hypersurfel> fs;
      EXPECT_TRUE(
          read_slice_surfels(store, Hyperslice::time_range(f, f, cap.fps), &fs, nullptr).is_ok());
      for (const Hypersurfel& h : fs) {
        if (h.label != kSynthFigure) continue;
        for (int a = 0; a < 3; ++a) {
          lo[a] = std::min<double>(lo[a], h.position[a]);
          hi[a] = std::max<double>(hi[a], h.position[a]);
        }
      }
    }
    lo -= Eigen::Vector3d::Constant(0.15);
    hi += Eigen::Vector3d::Constant(0.15);
    s.roi_box = std::make_unique<BoxRegion>(lo, hi, 0, last_frame, cap.fps);
  }
  // A stroke as a user paints it: dabs every 10 cm along `axis` over the samples of
  // `label` (within [lo, hi] on `cut_axis`) that the ROI holds at `frame`.
  auto stroke = [&](int frame, uint32_t label, int axis, int cut_axis, double lo, double hi) {
    std::vector<Hypersurfel> fs;
    EXPECT_TRUE(
        read_slice_surfels(store, Hyperslice::time_range(frame, frame, cap.fps), &fs, nullptr)
            .is_ok());
    std::map<int, std::pair<Eigen::Vector3d, int>> bins;
    for (const Hypersurfel& h : fs) {
      if (h.label != label || h.position[cut_axis] < lo || h.position[cut_axis] > hi ||
          !s.roi->contains(h))
        continue;
      auto it = bins.try_emplace(static_cast<int>(std::floor(h.position[axis] / 0.1)),
                                 Eigen::Vector3d::Zero(), 0)
                    .first;
      auto& b = it->second;
      b.first += Eigen::Vector3d(h.position[0], h.position[1], h.position[2]);
      ++b.second;
    }
    std::vector<BrushDab> dabs;
    for (const auto& [k, b] : bins) {
      if (b.second >= 20) dabs.push_back(BrushDab{b.first / b.second, frame});
    }
    return dabs;
  };
  auto join = [](std::vector<BrushDab> a, const std::vector<BrushDab>& b) {
    a.insert(a.end(), b.begin(), b.end());
    return a;
  };
  // Object: head to feet at frame 0 and at frame 3. Background: along and across the
  // floor's planks around the feet at frames 1 and 2.
  s.object = std::make_unique<SphereRegion>(
      join(stroke(0, kSynthFigure, 1, 0, -10, 10), stroke(3, kSynthFigure, 1, 0, -10, 10)), 0.06,
      cap.fps);
  s.background = std::make_unique<SphereRegion>(
      join(stroke(1, kSynthFloor, 0, 1, -1, 0.05), stroke(2, kSynthFloor, 2, 1, -1, 0.05)), 0.08,
      cap.fps);
  s.options.first_frame = 0;
  s.options.last_frame = last_frame;
  return s;
}

Strokes make_strokes(const Store& store) { return make_strokes(store, scene().capture, 3); }

double iou(const Store& store, const Region& roi, const std::vector<uint64_t>& sel, size_t* nodes,
           int frames = 4) {
  std::unordered_set<uint64_t> chosen(sel.begin(), sel.end());
  size_t inter = 0, uni = 0;
  *nodes = 0;
  for (int f = 0; f < frames; ++f) {
    std::vector<Hypersurfel> fs;
    EXPECT_TRUE(read_slice_surfels(store, Hyperslice::time_range(f, f, 25), &fs, nullptr).is_ok());
    for (const Hypersurfel& h : fs) {
      if (!roi.contains(h)) continue;
      ++*nodes;
      const bool truth = h.label == kSynthFigure, got = chosen.count(sample_id(h)) > 0;
      inter += truth && got;
      uni += truth || got;
    }
  }
  return uni ? double(inter) / uni : 0;
}

TEST(GraphCut, FourStrokesSelectTheFigureBetterThanColourAlone) {
  std::unique_ptr<Store> store;
  ASSERT_TRUE(
      Store::open(Env::posix(), scene().store, OpenMode::kReadOnly, 256 << 20, &store).is_ok());
  Strokes s = make_strokes(*store);
  std::vector<uint64_t> cut, gmm;
  GraphCutStats st;
  Status r = graphcut_select(*store, s.region(), *s.object, *s.background, s.options, &cut, &st);
  ASSERT_TRUE(r.is_ok()) << r.to_string();
  ASSERT_TRUE(
      gmm_only_select(*store, s.region(), *s.object, *s.background, s.options, &gmm).is_ok());
  size_t nodes = 0;
  const double cut_iou = iou(*store, s.region(), cut, &nodes),
               gmm_iou = iou(*store, s.region(), gmm, &nodes);
  std::printf(
      "[ figures  ] graph cut: IoU %.4f (%llu nodes, %llu + %llu seeds, %llu intra + %llu inter "
      "arcs, "
      "build %.2f s, solve %.2f s); colour-only GMM: IoU %.4f\n",
      cut_iou, (unsigned long long)st.nodes, (unsigned long long)st.object_seeds,
      (unsigned long long)st.background_seeds, (unsigned long long)st.intra_arcs,
      (unsigned long long)st.inter_arcs, st.build_seconds, st.solve_seconds, gmm_iou);
  EXPECT_GE(cut_iou, 0.97);
  EXPECT_GT(cut_iou, gmm_iou + 0.05) << "the graph must beat colour alone clearly";
}

// The part of the input at fault comes back as a value (GraphCutStats::failed_part), so a
// front end names its own option; the message says what is wrong.
TEST(GraphCut, MissingStrokesAreNamed) {
  std::unique_ptr<Store> store;
  ASSERT_TRUE(
      Store::open(Env::posix(), scene().store, OpenMode::kReadOnly, 256 << 20, &store).is_ok());
  Strokes s = make_strokes(*store);
  std::vector<uint64_t> out;
  GraphCutStats st;
  const SphereRegion nowhere(std::vector<BrushDab>{BrushDab{Eigen::Vector3d(50, 50, 50), 0}}, 0.1,
                             25);
  Status r = graphcut_select(*store, *s.roi, nowhere, *s.background, s.options, &out, &st);
  EXPECT_NE(r.message().find("no object stroke"), std::string::npos) << r.to_string();
  EXPECT_EQ(st.failed_part, CutPart::kObject);
  r = graphcut_select(*store, *s.roi, *s.object, nowhere, s.options, &out, &st);
  EXPECT_NE(r.message().find("no background stroke"), std::string::npos) << r.to_string();
  EXPECT_EQ(st.failed_part, CutPart::kBackground);
  const ScreenRegion empty =
      ScreenRegion::marquee(scene().capture.cameras[1].camera, 0, 0, 10, 10, 90, 99, 25);
  r = graphcut_select(*store, empty, *s.object, *s.background, s.options, &out, &st);
  EXPECT_NE(r.message().find("holds no samples"), std::string::npos) << r.to_string();
  EXPECT_EQ(st.failed_part, CutPart::kRoi);
  CutPart failed = CutPart::kNone;
  std::unique_ptr<GraphCutSession> session;
  r = GraphCutSession::start(*store, *s.roi, nowhere, *s.background, s.options, &session, &failed);
  EXPECT_FALSE(r.is_ok());
  EXPECT_EQ(failed, CutPart::kObject);
  std::vector<Hypersurfel> f0;
  ASSERT_TRUE(read_slice_surfels(*store, Hyperslice::time_range(0, 0, 25), &f0, nullptr).is_ok());
  const Hypersurfel* one = nullptr;
  for (const Hypersurfel& h : f0) {
    if (h.label == kSynthFigure && s.roi->contains(h)) one = &h;
  }
  ASSERT_NE(one, nullptr);
  const SphereRegion tiny(
      std::vector<BrushDab>{
          BrushDab{Eigen::Vector3d(one->position[0], one->position[1], one->position[2]), 0}},
      1e-5, 25);
  r = graphcut_select(*store, *s.roi, tiny, *s.background, s.options, &out, &st);
  EXPECT_NE(r.message().find("fewer than the 5 GMM components"), std::string::npos)
      << r.to_string();
  EXPECT_EQ(st.failed_part, CutPart::kObject);
}

// Twelve frames, strokes only in the first four: later windows learn the figure only
// through the seams.
test::SynthStore& long_scene() {
  static test::SynthStore* s = [] {
    SynthOptions o;
    o.cameras = 3;
    o.width = 240;
    o.height = 180;
    o.frames = 12;
    return new test::SynthStore(o);
  }();
  return *s;
}

// Samples in exactly one of a and b, over those in either.
double disagreement(std::vector<uint64_t> a, std::vector<uint64_t> b) {
  std::sort(a.begin(), a.end());
  std::sort(b.begin(), b.end());
  std::vector<uint64_t> x, u;
  std::set_symmetric_difference(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(x));
  std::set_union(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(u));
  return u.empty() ? 0 : double(x.size()) / u.size();
}

TEST(GraphCut, WindowedCutIsTheWholeCutWhenTheRoiFitsAndFollowsTheFigureWhenItDoesNot) {
  std::unique_ptr<Store> store;
  ASSERT_TRUE(Store::open(Env::posix(), long_scene().store, OpenMode::kReadOnly, 256 << 20, &store)
                  .is_ok());
  Strokes s = make_strokes(*store, long_scene().capture, 11);
  auto cut = [&](size_t max_bytes, int threads, std::vector<uint64_t>* ids, GraphCutStats* st) {
    GraphCutOptions o = s.options;
    o.max_graph_bytes = max_bytes;
    Status r;
    tbb::task_arena(threads).execute(
        [&] { r = graphcut_select(*store, s.region(), *s.object, *s.background, o, ids, st); });
    return r;
  };
  std::vector<uint64_t> whole, fits, windowed, windowed1;
  GraphCutStats sw, sf, sn, sn1;
  Status r = cut(0, 2, &whole, &sw);
  ASSERT_TRUE(r.is_ok()) << r.to_string();
  EXPECT_EQ(sw.windows, 1);
  const size_t per_node = graphcut_bytes_per_node(s.options);
  // Just enough for the whole ROI: one window, the whole-graph cut bit for bit.
  ASSERT_TRUE(cut(sw.nodes * per_node, 2, &fits, &sf).is_ok());
  EXPECT_EQ(sf.windows, 1);
  std::sort(whole.begin(), whole.end());
  std::sort(fits.begin(), fits.end());
  EXPECT_EQ(fits, whole);
  // 40 % of that: several windows, each under the budget.
  const size_t budget = sw.nodes * per_node * 2 / 5;
  r = cut(budget, 2, &windowed, &sn);
  ASSERT_TRUE(r.is_ok()) << r.to_string();
  ASSERT_TRUE(cut(budget, 1, &windowed1, &sn1).is_ok());
  EXPECT_EQ(windowed1, windowed) << "1 and 2 threads must agree bit for bit";
  size_t nodes = 0;
  const double iou_whole = iou(*store, s.region(), whole, &nodes, 12);
  const double iou_windowed = iou(*store, s.region(), windowed, &nodes, 12);
  const double diff = disagreement(whole, windowed);
  std::printf(
      "[ figures  ] 12 frames, strokes in frames 0-3: whole cut IoU %.4f (%llu nodes, %.0f MiB); "
      "%d windows of at most %llu nodes (%.1f MiB, budget %.1f MiB) IoU %.4f, %.2f %% of labels "
      "differ\n",
      iou_whole, (unsigned long long)sw.nodes, sw.max_window_bytes / 1048576.0, sn.windows,
      (unsigned long long)sn.max_window_nodes, sn.max_window_bytes / 1048576.0, budget / 1048576.0,
      iou_windowed, 100 * diff);
  EXPECT_GE(sn.windows, 4);
  EXPECT_LE(sn.max_window_bytes, budget);
  EXPECT_EQ(sn.nodes, sw.nodes);
  EXPECT_GE(iou_whole, 0.97);
  EXPECT_GE(iou_windowed, 0.97);
  EXPECT_LE(diff, 0.01);
  // Too small for even a seam, the overlap and one new frame: refused, naming the ROI.
  r = cut(sw.nodes * per_node / 12, 1, &windowed, &sn);
  EXPECT_NE(r.message().find("a graph-cut window may hold"), std::string::npos) << r.to_string();
  EXPECT_EQ(sn.failed_part, CutPart::kRoi);
}

TEST(GraphCut, RefinementReusesTheGraphAndLabelsAsAFreshCut) {
  std::unique_ptr<Store> store;
  ASSERT_TRUE(
      Store::open(Env::posix(), scene().store, OpenMode::kReadOnly, 256 << 20, &store).is_ok());
  Strokes s = make_strokes(*store);
  // Round 1: the strokes of frames 0 (object) and 2 (background); round 2 adds frames 3 and
  // 1 (whose background stroke lies outside the box ROI).
  std::vector<BrushDab> o1, o2, b1, b2;
  for (const BrushDab& d : s.object->dabs()) (d.frame == 0 ? o1 : o2).push_back(d);
  for (const BrushDab& d : s.background->dabs()) (d.frame == 2 ? b1 : b2).push_back(d);
  ASSERT_FALSE(o2.empty());
  ASSERT_FALSE(b2.empty());
  const SphereRegion obj1(o1, s.object->radius(), 25);
  const SphereRegion bg1(b1, s.background->radius(), 25);
  std::unique_ptr<GraphCutSession> session;
  Status r = GraphCutSession::start(*store, s.region(), obj1, bg1, s.options, &session);
  ASSERT_TRUE(r.is_ok()) << r.to_string();
  std::vector<uint64_t> first, refined, fresh;
  session->selected(&first);
  const GraphCutStats st1 = session->stats();
  // The first cut is graphcut_select's of its strokes.
  std::vector<uint64_t> fresh1;
  ASSERT_TRUE(graphcut_select(*store, s.region(), obj1, bg1, s.options, &fresh1, nullptr).is_ok());
  EXPECT_EQ(first, fresh1);
  r = session->refine(*s.object, *s.background);  // all four strokes
  ASSERT_TRUE(r.is_ok()) << r.to_string();
  session->selected(&refined);
  const GraphCutStats st2 = session->stats();
  GraphCutStats sf;
  ASSERT_TRUE(graphcut_select(*store, s.region(), *s.object, *s.background, s.options, &fresh, &sf)
                  .is_ok());
  EXPECT_EQ(st2.object_stroke_samples, sf.object_stroke_samples);
  EXPECT_EQ(st2.background_stroke_samples, sf.background_stroke_samples);
  EXPECT_EQ(st2.selected, sf.selected);
  size_t nodes = 0;
  const double iou1 = iou(*store, s.region(), first, &nodes),
               iou2 = iou(*store, s.region(), refined, &nodes);
  const double diff = disagreement(refined, fresh);
  std::printf(
      "[ figures  ] refinement: 2 strokes IoU %.4f (build %.2f s, solve %.3f s); +2 strokes IoU "
      "%.4f "
      "(t-links %.3f s, solve %.3f s reusing the trees); fresh cut with all 4: build %.2f s, solve "
      "%.3f s; "
      "refined vs fresh: %.4f %% of labels differ\n",
      iou1, st1.build_seconds, st1.solve_seconds, iou2, st2.build_seconds, st2.solve_seconds,
      sf.build_seconds, sf.solve_seconds, 100 * diff);
  EXPECT_EQ(st2.object_seeds, sf.object_seeds);
  EXPECT_EQ(st2.background_seeds, sf.background_seeds);
  EXPECT_EQ(refined, fresh) << "the refined cut must be the fresh cut of all strokes, bit for bit";
  EXPECT_GE(iou2, 0.97);
  // Taking strokes back (the first ones again, then the object strokes swapped for the
  // background's and back) re-cuts as freshly: no paint of an earlier cut stays.
  std::vector<uint64_t> again;
  ASSERT_TRUE(session->refine(obj1, bg1).is_ok());
  session->selected(&again);
  EXPECT_EQ(again, first);
  const SphereRegion obj_b(b1, s.object->radius(), 25), bg_o(o1, s.object->radius(), 25);
  std::vector<uint64_t> swapped, swapped_fresh;
  ASSERT_TRUE(session->refine(obj_b, bg_o).is_ok());
  session->selected(&swapped);
  ASSERT_TRUE(
      graphcut_select(*store, s.region(), obj_b, bg_o, s.options, &swapped_fresh, nullptr).is_ok());
  EXPECT_EQ(swapped, swapped_fresh);
  EXPECT_NE(swapped, first);
  ASSERT_TRUE(session->refine(*s.object, *s.background).is_ok());
  session->selected(&again);
  EXPECT_EQ(again, fresh);
  // Random halves of the dabs, one after another on the same session: each refinement is
  // the fresh cut of its strokes.
  std::mt19937 rng(7);
  int compared = 0;
  for (int round = 0; round < 4; ++round) {
    std::vector<BrushDab> ro, rb;
    for (const BrushDab& d : s.object->dabs())
      if (rng() % 2) ro.push_back(d);
    for (const BrushDab& d : s.background->dabs())
      if (rng() % 2) rb.push_back(d);
    const SphereRegion obj_r(ro, s.object->radius(), 25), bg_r(rb, s.object->radius(), 25);
    std::vector<uint64_t> a, b;
    const Status fr = graphcut_select(*store, s.region(), obj_r, bg_r, s.options, &b, nullptr);
    const Status rr = session->refine(obj_r, bg_r);
    ASSERT_EQ(fr.is_ok(), rr.is_ok()) << fr.to_string() << " / " << rr.to_string();
    if (!rr.is_ok()) {
      ASSERT_TRUE(
          GraphCutSession::start(*store, s.region(), obj1, bg1, s.options, &session).is_ok());
      continue;
    }
    session->selected(&a);
    EXPECT_EQ(a, b) << "round " << round << ": " << ro.size() << " + " << rb.size() << " dabs";
    ++compared;
  }
  EXPECT_GE(compared, 3) << "most random halves seed both sides";
}

}  // namespace
}  // namespace hv
