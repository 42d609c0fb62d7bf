// 4D graph-cut object selection (Sect. 4.2-4.4); see ops/graphcut.h.
#include "ops/graphcut.h"

#include <maxflow.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <nanoflann.hpp>
#include <unordered_set>

#include "ops/slice.h"
#include "ops/slice_reader.h"
#include "ops/src/gmm.h"

namespace hv {
namespace {

using Clock = std::chrono::steady_clock;

struct Node {
  float p[3];
  Eigen::Vector3d c;  // colour in [0,1]
  Eigen::Vector3d n;
  int frame;
  int8_t gamma;  // +1 object (S), -1 background (N), 0 unlabelled
  uint64_t id;
};

// nanoflann over the nodes of one frame: indices [begin, end).
struct FrameCloud {
  const std::vector<Node>& nodes;
  size_t begin, end;
  size_t kdtree_get_point_count() const { return end - begin; }
  float kdtree_get_pt(size_t i, size_t d) const { return nodes[begin + i].p[d]; }
  template <class B>
  bool kdtree_get_bbox(B&) const { return false; }
};
using FrameTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, FrameCloud>, FrameCloud, 3, uint32_t>;

struct Collected {
  std::vector<Node> nodes;
  std::vector<size_t> frame_begin;  // per frame in [first, last], plus the end
  uint64_t seeds_s = 0, seeds_n = 0;
};

Status collect(const Store& store, const Region& roi, const Region& object, const Region& background,
               const GraphCutOptions& o, Collected* out) {
  const double fps = store.options().grid.fps;
  for (int f = o.first_frame; f <= o.last_frame; ++f) {
    out->frame_begin.push_back(out->nodes.size());
    std::vector<Hypersurfel> s;
    HV_RETURN_IF_ERROR(read_slice_surfels(store, Hyperslice::time_range(f, f, fps), &s, nullptr));
    for (const Hypersurfel& h : s) {
      if (!roi.contains(h)) continue;
      Node n;
      std::copy(h.position, h.position + 3, n.p);
      n.c = Eigen::Vector3d(h.colour[0], h.colour[1], h.colour[2]) / 255.0;
      n.n = Eigen::Vector3d(h.normal[0], h.normal[1], h.normal[2]);
      n.frame = f;
      n.gamma = object.contains(h) ? 1 : background.contains(h) ? -1 : 0;  // object paint wins a tie
      n.id = sample_id(h);
      out->seeds_s += n.gamma == 1;
      out->seeds_n += n.gamma == -1;
      out->nodes.push_back(n);
    }
  }
  out->frame_begin.push_back(out->nodes.size());
  if (out->nodes.empty()) return Status::invalid_argument("roi: the region of interest holds no samples");
  if (out->seeds_s == 0) return Status::invalid_argument("object: no object stroke touches a sample in the region of interest");
  if (out->seeds_n == 0) return Status::invalid_argument("background: no background stroke touches a sample in the region of interest");
  for (auto [count, which] : {std::pair<uint64_t, const char*>{out->seeds_s, "object"}, {out->seeds_n, "background"}}) {
    if (count < static_cast<uint64_t>(o.gmm_components)) {
      return Status::invalid_argument(std::string(which) + ": the strokes cover " + std::to_string(count) +
                                      " samples, fewer than the " + std::to_string(o.gmm_components) +
                                      " GMM components");
    }
  }
  return Status::ok();
}

void fit_gmms(const Collected& c, const GraphCutOptions& o, ColourGmm* s, ColourGmm* n) {
  std::vector<Eigen::Vector3d> cs, cn;
  for (const Node& x : c.nodes) {
    if (x.gamma > 0) cs.push_back(x.c);
    if (x.gamma < 0) cn.push_back(x.c);
  }
  s->fit(cs, o.gmm_components);
  n->fit(cn, o.gmm_components);
}

}  // namespace

uint64_t sample_id(const Hypersurfel& s) {
  uint64_t h = 1469598103934665603ull;
  auto eat = [&](const void* p, size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
  };
  eat(s.position, sizeof(s.position));
  eat(&s.t, sizeof(s.t));
  eat(&s.camera, sizeof(s.camera));
  return h;
}

IdRegion::IdRegion(std::vector<uint64_t> ids) : ids_(std::move(ids)) { std::sort(ids_.begin(), ids_.end()); }

bool IdRegion::contains(const Hypersurfel& s) const {
  return std::binary_search(ids_.begin(), ids_.end(), sample_id(s));
}

Status graphcut_select(const Store& store, const Region& roi, const Region& object, const Region& background,
                       const GraphCutOptions& o, std::vector<uint64_t>* selected, GraphCutStats* stats) {
  const auto t0 = Clock::now();
  Collected c;
  HV_RETURN_IF_ERROR(collect(store, roi, object, background, o, &c));
  ColourGmm gs, gn;
  fit_gmms(c, o, &gs, &gn);
  const size_t n = c.nodes.size();
  const double upm = store.options().units_per_metre;
  const float r_i2 = static_cast<float>(std::pow(o.r_intra * upm, 2));
  const float r_t2 = static_cast<float>(std::pow(o.r_inter * upm, 2));
  using Graph = maxflow::Graph_DDD;
  Graph g(static_cast<int>(n), static_cast<int>(n * (o.k + o.k / 2)));
  g.add_node(static_cast<int>(n));
  constexpr double kInf = 1e9;
  // Data terms: the table of Sect. 4.4. The source is S: a node left on the sink side pays
  // its source capacity E_D(N)... read the other way: cap_source = E_D(p = N), cap_sink = E_D(p = S).
  for (size_t i = 0; i < n; ++i) {
    const Node& x = c.nodes[i];
    if (x.gamma > 0) {
      g.add_tweights(static_cast<int>(i), kInf, 0);
    } else if (x.gamma < 0) {
      g.add_tweights(static_cast<int>(i), 0, kInf);
    } else {
      const double ds = gs.neg_log_likelihood(x.c), dn = gn.neg_log_likelihood(x.c);
      const double sum = ds + dn > 0 ? ds + dn : 1.0;
      g.add_tweights(static_cast<int>(i), dn / sum, ds / sum);
    }
  }
  // Arcs, Eq. (6) weighted by lambda_I and lambda_T.
  auto smooth = [&](const Node& a, const Node& b, double* w) {
    const double dc = (a.c - b.c).cwiseAbs().mean(), dnrm = 0.5 * (1.0 - a.n.dot(b.n));
    if (dc > o.max_colour_diff || dnrm > o.max_normal_diff) return false;  // evidently unrelated
    *w = std::exp(-dc * dc / (2 * o.eta_c * o.eta_c)) + std::exp(-dnrm * dnrm / (2 * o.eta_n * o.eta_n));
    return true;
  };
  GraphCutStats st;
  const int frames = o.last_frame - o.first_frame + 1;
  std::vector<std::unique_ptr<FrameCloud>> clouds(frames);
  std::vector<std::unique_ptr<FrameTree>> trees(frames);
  for (int f = 0; f < frames; ++f) {
    clouds[f] = std::make_unique<FrameCloud>(FrameCloud{c.nodes, c.frame_begin[f], c.frame_begin[f + 1]});
    trees[f] = std::make_unique<FrameTree>(3, *clouds[f], nanoflann::KDTreeSingleIndexAdaptorParams(16));
    trees[f]->buildIndex();
  }
  std::unordered_set<uint64_t> seen;
  std::vector<uint32_t> idx(o.k + 1);
  std::vector<float> d2(o.k + 1);
  for (int f = 0; f < frames; ++f) {
    for (size_t i = c.frame_begin[f]; i < c.frame_begin[f + 1]; ++i) {
      const Node& a = c.nodes[i];
      // Intra-frame: the k nearest within r_I.
      if (clouds[f]->kdtree_get_point_count() > 1) {
        const size_t want = std::min<size_t>(o.k + 1, clouds[f]->kdtree_get_point_count());
        const size_t got = trees[f]->knnSearch(a.p, want, idx.data(), d2.data());
        for (size_t q = 0; q < got; ++q) {
          const size_t j = c.frame_begin[f] + idx[q];
          if (j == i || d2[q] > r_i2) continue;
          const uint64_t key = std::min(i, j) * n + std::max(i, j);
          if (!seen.insert(key).second) continue;
          double w;
          if (!smooth(a, c.nodes[j], &w)) continue;
          g.add_edge(static_cast<int>(i), static_cast<int>(j), o.lambda_intra * w, o.lambda_intra * w);
          ++st.intra_arcs;
        }
      }
      // Inter-frame: the k/2 nearest within r_T in frame t+1 (t-1 is the other side of the
      // same arcs).
      if (f + 1 < frames && clouds[f + 1]->kdtree_get_point_count() > 0) {
        const size_t want = std::min<size_t>(std::max(1, o.k / 2), clouds[f + 1]->kdtree_get_point_count());
        const size_t got = trees[f + 1]->knnSearch(a.p, want, idx.data(), d2.data());
        for (size_t q = 0; q < got; ++q) {
          if (d2[q] > r_t2) continue;
          const size_t j = c.frame_begin[f + 1] + idx[q];
          double w;
          if (!smooth(a, c.nodes[j], &w)) continue;
          g.add_edge(static_cast<int>(i), static_cast<int>(j), o.lambda_inter * w, o.lambda_inter * w);
          ++st.inter_arcs;
        }
      }
    }
  }
  const auto t1 = Clock::now();
  st.flow = g.maxflow();  // Boykov-Kolmogorov
  const auto t2 = Clock::now();
  selected->clear();
  for (size_t i = 0; i < n; ++i) {
    if (g.what_segment(static_cast<int>(i)) == Graph::SOURCE) selected->push_back(c.nodes[i].id);
  }
  st.nodes = n;
  st.object_seeds = c.seeds_s;
  st.background_seeds = c.seeds_n;
  st.selected = selected->size();
  st.build_seconds = std::chrono::duration<double>(t1 - t0).count();
  st.solve_seconds = std::chrono::duration<double>(t2 - t1).count();
  if (stats) *stats = st;
  return Status::ok();
}

Status gmm_only_select(const Store& store, const Region& roi, const Region& object, const Region& background,
                       const GraphCutOptions& o, std::vector<uint64_t>* selected) {
  Collected c;
  HV_RETURN_IF_ERROR(collect(store, roi, object, background, o, &c));
  ColourGmm gs, gn;
  fit_gmms(c, o, &gs, &gn);
  selected->clear();
  for (const Node& x : c.nodes) {
    const bool s = x.gamma > 0 || (x.gamma == 0 && gs.neg_log_likelihood(x.c) < gn.neg_log_likelihood(x.c));
    if (s) selected->push_back(x.id);
  }
  return Status::ok();
}

}  // namespace hv
