// The graph cut from screen input only, as on real footage (issue: the cut on real footage
// and from screen strokes): synthetic captures with MSR-like 8-bit inverse depth and
// flying pixels, painted in two views, and strokes painted in views checked against the
// same points given as spheres on the true surface.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <algorithm>
#include <cstdio>
#include <memory>

#include "ingest/capture.h"
#include "ingest/frame_images.h"
#include "ingest/synth/synth.h"
#include "ops/ops.h"
#include "tests/support/test_support.h"

namespace hv {
namespace {

struct Pixel {
  int x, y;
};

// The figure's bounding box and paint in one camera's ground-truth ids at frame 0: a
// stroke down its middle (pixels at least 3 px inside it), and a loop around it just
// outside its box (pixels at least 4 px off it).
struct ViewPaint {
  int x0 = 1 << 20, y0 = 1 << 20, x1 = -1, y1 = -1;
  std::vector<Pixel> object, background;
};

ViewPaint paint_view(const Capture& cap, int camera) {
  FrameImages img;
  ViewPaint v;
  if (!load_camera_frame(cap, camera, 0, &img).is_ok()) return v;
  const int w = img.width, h = img.height;
  auto figure = [&](int x, int y) {
    return x >= 0 && y >= 0 && x < w && y < h &&
           img.ids[static_cast<size_t>(y) * w + x] == kSynthFigure;
  };
  auto near_figure = [&](int x, int y, int r) {
    for (int dy = -r; dy <= r; ++dy) {
      for (int dx = -r; dx <= r; ++dx) {
        if (figure(x + dx, y + dy)) return true;
      }
    }
    return false;
  };
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (figure(x, y))
        v.x0 = std::min(v.x0, x), v.x1 = std::max(v.x1, x), v.y0 = std::min(v.y0, y),
        v.y1 = std::max(v.y1, y);
    }
  }
  for (int y = v.y0 + 4; y <= v.y1 - 4; y += 6) {
    int sum = 0, n = 0;
    for (int x = v.x0; x <= v.x1; ++x) {
      if (figure(x, y)) sum += x, ++n;
    }
    const int cx = n ? sum / n : -1;
    bool inside = true;
    for (int d = -3; d <= 3 && inside; ++d) inside = figure(cx + d, y) && figure(cx, y + d);
    if (inside) v.object.push_back({cx, y});
  }
  const int m = 4, lx = std::max(0, v.x0 - m), hx = std::min(w - 1, v.x1 + m),
            ly = std::max(0, v.y0 - m), hy = std::min(h - 1, v.y1 + m);
  for (int x = lx; x <= hx; x += 4) v.background.push_back({x, hy});
  for (int y = hy; y >= ly; y -= 4) v.background.push_back({hx, y});
  for (int x = hx; x >= lx; x -= 4) v.background.push_back({x, ly});
  for (int y = ly; y <= hy; y += 4) v.background.push_back({lx, y});
  v.background.erase(std::remove_if(v.background.begin(), v.background.end(),
                                    [&](const Pixel& p) { return near_figure(p.x, p.y, 4); }),
                     v.background.end());
  return v;
}

std::string points(const std::vector<Pixel>& px) {
  std::string s;
  for (const Pixel& p : px)
    s += (s.empty() ? "" : ", ") + std::to_string(p.x) + ", " + std::to_string(p.y);
  return s;
}

// IoU of the named selection against the figure's ground-truth labels, over every sample
// of frame 0; *labels receives (id, selected) of every sample.
double selection_iou(const std::string& store_path, const std::string& name,
                     std::vector<std::pair<uint64_t, bool>>* labels) {
  std::unique_ptr<Store> s;
  if (!Store::open(Env::posix(), store_path, OpenMode::kReadOnly, 64 << 20, &s).is_ok()) return -1;
  uint32_t mask = 0;
  if (!selection_mask(*s, name, &mask).is_ok()) return -1;
  std::vector<Hypersurfel> fs;
  if (!read_slice_surfels(*s, Hyperslice::time_range(0, 0, s->options().grid.fps), &fs, nullptr)
           .is_ok())
    return -1;
  uint64_t sel = 0, hit = 0, fig = 0;
  for (const Hypersurfel& h : fs) {
    const bool in = (h.selection & mask) != 0, truth = h.label == kSynthFigure;
    sel += in, hit += in && truth, fig += truth;
    if (labels) labels->emplace_back(h.id, in);
  }
  return static_cast<double>(hit) / (sel + fig - hit);
}

std::string synth_and_ingest(const test::ScratchDir& d, const std::string& synth_options) {
  test::RunResult r = test::run_hv("synth -q --cameras 4 --width 320 --height 240 --frames 1 " +
                                   synth_options + " " + d / "cap");
  if (r.exit_code != 0) return r.output;
  r = test::run_hv("ingest -q " + d / "cap/capture.toml " + d / "store");
  return r.exit_code == 0 ? "" : r.output;
}

// MSR-like footage: 8-bit inverse depth between 1.5 and 8 m (2.6 cm steps at 3.5 m) and
// flying pixels on half the depth edges. The ROI is two marquees (cam0's and cam2's
// boxes around the figure), the paint 4 strokes: down the figure and around it, in each
// of the two views. No box, no sphere.
TEST(ViewStrokes, QuantisedDepthWithFlyingPixelsCutFromTwoViews) {
  test::ScratchDir d("viewcut");
  ASSERT_EQ(synth_and_ingest(d, "--depth-8bit 1.5:8 --flying-pixels 0.5"), "");
  Capture cap;
  ASSERT_TRUE(load_capture(d / "cap/capture.toml", &cap).is_ok());
  ASSERT_EQ(cap.cameras[0].encoding.kind, DepthEncoding::Kind::kMsrInverse8);
  std::string roi = "roi_marquees = [", object = "object_strokes = [",
              background = "background_strokes = [";
  for (int c : {0, 2}) {
    const ViewPaint v = paint_view(cap, c);
    ASSERT_GE(v.object.size(), 3u) << "cam" << c;
    const std::string cam = "{camera = \"cam" + std::to_string(c) + "\", points = [";
    roi += cam + std::to_string(v.x0 - 6) + ", " + std::to_string(v.y0 - 6) + ", " +
           std::to_string(v.x1 + 6) + ", " + std::to_string(v.y1 + 6) + "]}, ";
    object += cam + points(v.object) + "]}, ";
    background += cam + points(v.background) + "]}, ";
  }
  const std::string head =
      "[job]\nstore = \"" + d / "store" +
      "\"\n\n[[step]]\nop = \"ops.select.graphcut\"\n"
      "name = \"figure\"\nradius = 0.03\ndepth = \"median\"\nr_intra = 0.05\nr_inter = 0.08\n";
  const std::string strokes = roi + "]\n" + object + "]\n" + background + "]\n";
  double iou[2];
  for (bool grid : {false, true}) {
    test::write_text(d / "cut.toml", head + strokes + (grid ? "grid_arcs = true\n" : ""));
    std::remove((d / "cut.toml.journal").c_str());
    test::RunResult r = test::run_hv("run -q " + d / "cut.toml");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    iou[grid] = selection_iou(d / "store", "figure", nullptr);
  }
  std::printf(
      "[ figures  ] 8-bit inverse depth + flying pixels, 320x240, 2 marquees and 4 strokes in cam0 "
      "and cam2: "
      "IoU %.4f with the pixel-grid arcs, %.4f without\n",
      iou[1], iou[0]);
  EXPECT_GE(iou[1], 0.97);
}

// Strokes painted in views 0 and 2, one point each, against spheres at the true surface
// points of the same pixels (ray-cast from the synthetic scene): the labels agree.
TEST(ViewStrokes, StrokesPaintedInTwoViewsEqualTheSamePointsAsSpheres) {
  test::ScratchDir d("viewspheres");
  ASSERT_EQ(synth_and_ingest(d, ""), "");
  Capture cap;
  ASSERT_TRUE(load_capture(d / "cap/capture.toml", &cap).is_ok());
  std::string object = "object_strokes = [", background = "background_strokes = [", spheres_s,
              spheres_n;
  auto sphere = [&](const Camera& cam, const Pixel& p) {
    const Eigen::Vector3d o = cam.centre();
    const Eigen::Vector3d dir =
        (cam.R.transpose() * cam.K.inverse() * Eigen::Vector3d(p.x, p.y, 1)).normalized();
    double t = 0, n[3], a[3];
    if (synth_trace(0.0, o.data(), dir.data(), &t, n, a) == 0) return std::string();
    const Eigen::Vector3d x = o + t * dir;
    const Eigen::Vector3d lo(-2.0, -0.1, -1.3), hi(1.0, 2.0, 0.1);  // the ROI below, less the brush
    if ((x.array() < lo.array() + 0.05).any() || (x.array() > hi.array() - 0.05).any())
      return std::string();
    return std::to_string(x.x()) + ", " + std::to_string(x.y()) + ", " + std::to_string(x.z()) +
           ", 0, ";
  };
  int strokes = 0;
  for (int c : {0, 2}) {
    const ViewPaint v = paint_view(cap, c);
    const Camera& cam = cap.cameras[c].camera;
    for (size_t i = 0; i < v.object.size(); i += 2) {
      const std::string centre = sphere(cam, v.object[i]);
      if (centre.empty()) continue;
      object +=
          "{camera = \"cam" + std::to_string(c) + "\", points = [" + points({v.object[i]}) + "]}, ";
      spheres_s += centre, ++strokes;
    }
    for (size_t i = 0; i < v.background.size(); i += 6) {
      const std::string centre = sphere(cam, v.background[i]);
      if (centre.empty()) continue;
      background += "{camera = \"cam" + std::to_string(c) + "\", points = [" +
                    points({v.background[i]}) + "]}, ";
      spheres_n += centre, ++strokes;
    }
  }
  const std::string head =
      "[job]\nstore = \"" + d / "store" +
      "\"\n\n[[step]]\nop = \"ops.select.graphcut\"\n"
      "roi = [-2.0, -0.1, -1.3, 1.0, 2.0, 0.1]\nradius = 0.05\ndepth = \"median\"\n";
  test::write_text(d / "views.toml",
                   head + "name = \"views\"\n" + object + "]\n" + background + "]\n");
  // The same, with cam2's strokes painted on the view of a render step (step 3, through
  // cam2's matrices): a render's camera and a capture camera are one to the brush.
  std::string on_view = head + "name = \"onview\"\n" + object + "]\n" + background + "]\n";
  for (size_t p = on_view.find("camera = \"cam2\""); p != std::string::npos;
       p = on_view.find("camera = \"cam2\"")) {
    on_view.replace(p, 15, "view = 3");
  }
  const Camera& c2 = cap.cameras[2].camera;
  char matrices[512];
  std::snprintf(matrices, sizeof(matrices),
                "K = [%.17g, %.17g, %.17g, %.17g, %.17g, %.17g, 0, 0, 1]\nworld_to_camera = "
                "[%.17g, %.17g, %.17g, "
                "%.17g, %.17g, %.17g, %.17g, %.17g, %.17g, %.17g, %.17g, %.17g]\n",
                c2.K(0, 0), c2.K(0, 1), c2.K(0, 2), c2.K(1, 0), c2.K(1, 1), c2.K(1, 2), c2.R(0, 0),
                c2.R(0, 1), c2.R(0, 2), c2.t(0), c2.R(1, 0), c2.R(1, 1), c2.R(1, 2), c2.t(1),
                c2.R(2, 0), c2.R(2, 1), c2.R(2, 2), c2.t(2));
  test::write_text(d / "onview.toml",
                   on_view +
                       "\n[[step]]\nop = \"ops.slice\"\nkind = \"time\"\n\n[[step]]\n"
                       "op = \"render.splat\"\ncamera = \"matrix\"\nwidth = 320\nheight = 240\n" +
                       matrices + "exr = false\noutput = \"" + d / "onview" + "\"\n");
  test::write_text(d / "spheres.toml", head + "name = \"spheres\"\nobject = [" +
                                           spheres_s.substr(0, spheres_s.size() - 2) +
                                           "]\nbackground = [" +
                                           spheres_n.substr(0, spheres_n.size() - 2) + "]\n");
  for (const char* job : {"views.toml", "spheres.toml", "onview.toml"}) {
    test::RunResult r = test::run_hv("run -q " + d / job);
    ASSERT_EQ(r.exit_code, 0) << job << ": " << r.output;
  }
  std::vector<std::pair<uint64_t, bool>> a, b;
  const double iou_views = selection_iou(d / "store", "views", &a),
               iou_spheres = selection_iou(d / "store", "spheres", &b);
  // A farm's shards only read the store: they run once the cut has committed, and not
  // after its strokes change (the commit's note holds every stroke, not their count).
  test::RunResult shard = test::run_hv("run -q " + d / "onview.toml --shard 0/2");
  EXPECT_EQ(shard.exit_code, 0) << shard.output;
  std::string moved = test::read_text(d / "onview.toml");
  const size_t at = moved.find("points = [") + 10, comma = moved.find(',', at);
  moved.replace(at, comma - at,
                std::to_string(std::stoi(moved.substr(at, comma - at)) + 1));  // one pixel right
  test::write_text(d / "onview.toml", moved);  // the same job file, edited
  shard = test::run_hv("run -q " + d / "onview.toml --shard 0/2");
  EXPECT_EQ(shard.exit_code, 1) << shard.output;
  EXPECT_NE(shard.output.find("changes the store and has not run yet"), std::string::npos)
      << shard.output;
  std::vector<std::pair<uint64_t, bool>> on_view_labels;
  selection_iou(d / "store", "onview", &on_view_labels);
  EXPECT_EQ(on_view_labels, a) << "strokes on a render step's view of cam2 are strokes in cam2";
  ASSERT_EQ(a.size(), b.size());
  size_t differ = 0;
  for (size_t i = 0; i < a.size(); ++i) differ += a[i].second != b[i].second;
  const double share = static_cast<double>(differ) / a.size();
  std::printf(
      "[ figures  ] %d one-point strokes in cam0 and cam2 vs spheres on the true surface: %.3f %% "
      "of labels "
      "differ (IoU %.4f vs %.4f)\n",
      strokes, 100 * share, iou_views, iou_spheres);
  EXPECT_LE(share, 0.005);
  EXPECT_GT(iou_views, 0.9);
}

}  // namespace
}  // namespace hv
