// One graph-cut window: kNN arcs, t-links and max-flow; see ops/src/cut_graph.h.
#include "ops/src/cut_graph.h"

#include <maxflow.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <nanoflann.hpp>

namespace hv {
namespace {

constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();
constexpr double kInf = 1e9;
constexpr size_t kMaxflowNodeBytes = 48, kMaxflowArcBytes = 32;  // libmaxflow's node and arc, 64-bit, double caps

// nanoflann over the nodes of one frame: indices [begin, end).
struct FrameCloud {
  const std::vector<CutNode>* nodes;
  size_t begin, end;
  size_t kdtree_get_point_count() const { return end - begin; }
  float kdtree_get_pt(size_t i, size_t d) const { return (*nodes)[begin + i].p[d]; }
  template <class B>
  bool kdtree_get_bbox(B&) const { return false; }
};
using FrameTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, FrameCloud>, FrameCloud, 3, uint32_t>;

int intra_slots(const GraphCutOptions& o) { return o.k; }
int inter_slots(const GraphCutOptions& o) { return std::max(1, o.k / 2); }

}  // namespace

size_t cut_bytes_per_node(const GraphCutOptions& o) {
  const size_t slots = intra_slots(o) + inter_slots(o);
  return sizeof(CutNode) + slots * (sizeof(uint32_t) + sizeof(float)) + kMaxflowNodeBytes + 2 * sizeof(double) +
         slots * 2 * kMaxflowArcBytes + 2 * sizeof(uint32_t) /* kd-tree index */;
}

CutGraph::CutGraph(std::vector<CutNode> nodes, std::vector<size_t> frame_begin)
    : nodes_(std::move(nodes)), frame_begin_(std::move(frame_begin)) {}

CutGraph::~CutGraph() = default;

void CutGraph::build(const GraphCutOptions& o, double units_per_metre, GraphCutStats* stats) {
  const size_t n = nodes_.size();
  const int frames = static_cast<int>(frame_begin_.size()) - 1;
  const float r_i2 = static_cast<float>(std::pow(o.r_intra * units_per_metre, 2));
  const float r_t2 = static_cast<float>(std::pow(o.r_inter * units_per_metre, 2));
  std::vector<FrameCloud> clouds(frames);
  std::vector<std::unique_ptr<FrameTree>> trees(frames);
  tbb::parallel_for(0, frames, [&](int f) {
    clouds[f] = FrameCloud{&nodes_, frame_begin_[f], frame_begin_[f + 1]};
    trees[f] = std::make_unique<FrameTree>(3, clouds[f], nanoflann::KDTreeSingleIndexAdaptorParams(16));
    trees[f]->buildIndex();
  });
  // Eq. (6), or false if the pair is evidently unrelated (no arc).
  auto smooth = [&](const CutNode& a, const CutNode& b, float* w) {
    const double dc = (a.c - b.c).cwiseAbs().mean(), dn = 0.5 * (1.0 - a.n.dot(b.n));
    if (dc > o.max_colour_diff || dn > o.max_normal_diff) return false;
    *w = static_cast<float>(std::exp(-dc * dc / (2 * o.eta_c * o.eta_c)) + std::exp(-dn * dn / (2 * o.eta_n * o.eta_n)));
    return true;
  };
  const int ki = intra_slots(o), kt = inter_slots(o), slots = ki + kt;
  std::vector<uint32_t> nbr(n * slots, kNone);  // window indices; intra first, then inter
  std::vector<float> w(n * slots, -1.0f);       // arc weight; < 0: no arc
  // Neighbours, per frame in parallel over nodes.
  for (int f = 0; f < frames; ++f) {
    const size_t b = frame_begin_[f], e = frame_begin_[f + 1];
    tbb::parallel_for(tbb::blocked_range<size_t>(b, e, 1024), [&](const tbb::blocked_range<size_t>& r) {
      std::vector<uint32_t> idx(ki + 1);
      std::vector<float> d2(ki + 1);
      for (size_t i = r.begin(); i != r.end(); ++i) {
        const CutNode& a = nodes_[i];
        // Intra-frame: the k nearest within r_I (the query returns the node itself too).
        const size_t want = std::min<size_t>(ki + 1, e - b);
        size_t got = want > 1 ? trees[f]->knnSearch(a.p, want, idx.data(), d2.data()) : 0;
        int s = 0;
        for (size_t q = 0; q < got && s < ki; ++q) {
          const size_t j = b + idx[q];
          if (j == i || d2[q] > r_i2) continue;
          nbr[i * slots + s] = static_cast<uint32_t>(j);
          if (!smooth(a, nodes_[j], &w[i * slots + s])) w[i * slots + s] = -1.0f;
          ++s;
        }
        // Inter-frame: the k/2 nearest within r_T in frame t+1 (t-1 is the other side of
        // the same arcs).
        if (f + 1 >= frames || frame_begin_[f + 2] == frame_begin_[f + 1]) continue;
        const size_t nb = frame_begin_[f + 1];
        got = trees[f + 1]->knnSearch(a.p, std::min<size_t>(kt, frame_begin_[f + 2] - nb), idx.data(), d2.data());
        s = ki;
        for (size_t q = 0; q < got; ++q) {
          if (d2[q] > r_t2) continue;
          const size_t j = nb + idx[q];
          nbr[i * slots + s] = static_cast<uint32_t>(j);
          if (!smooth(a, nodes_[j], &w[i * slots + s])) w[i * slots + s] = -1.0f;
          ++s;
        }
      }
    });
  }
  trees.clear();
  // An intra pair found from both ends is one arc, kept at its lower index.
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4096), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i != r.end(); ++i) {
      for (int s = 0; s < ki; ++s) {
        const uint32_t j = nbr[i * slots + s];
        if (j == kNone || j > i) continue;
        for (int q = 0; q < ki; ++q) {
          if (nbr[static_cast<size_t>(j) * slots + q] == i) {
            w[i * slots + s] = -1.0f;
            break;
          }
        }
      }
    }
  });
  uint64_t intra = 0, inter = 0;
  for (size_t i = 0; i < n * slots; ++i) {
    if (w[i] >= 0) ++((i % slots) < static_cast<size_t>(ki) ? intra : inter);
  }
  edges_ = intra + inter;
  graph_ = std::make_unique<Graph>(static_cast<int>(n), static_cast<int>(std::max<uint64_t>(1, edges_)));
  graph_->add_node(static_cast<int>(n));
  for (size_t i = 0; i < n; ++i) {
    for (int s = 0; s < slots; ++s) {
      const float x = w[i * slots + s];
      if (x < 0) continue;
      const double cap = (s < ki ? o.lambda_intra : o.lambda_inter) * x;  // lambda_I / lambda_T, Eq. (4)
      graph_->add_edge(static_cast<int>(i), static_cast<int>(nbr[i * slots + s]), cap, cap);
    }
  }
  if (stats) {
    stats->intra_arcs += intra;
    stats->inter_arcs += inter;
  }
}

void CutGraph::set_data_terms(const ColourGmm& object, const ColourGmm& background) {
  const size_t n = nodes_.size();
  std::vector<double> src(n), snk(n);
  // The source is S. A node cut to the sink side (N) pays its source capacity, so
  // cap_source = E_D(p = N) and cap_sink = E_D(p = S) (Sect. 4.4's table).
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4096), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i != r.end(); ++i) {
      const CutNode& x = nodes_[i];
      if (x.gamma > 0) {
        src[i] = kInf, snk[i] = 0;
      } else if (x.gamma < 0) {
        src[i] = 0, snk[i] = kInf;
      } else {
        const double ds = object.neg_log_likelihood(x.c), dn = background.neg_log_likelihood(x.c);  // Eq. (5)
        const double sum = ds + dn > 0 ? ds + dn : 1.0;
        src[i] = dn / sum, snk[i] = ds / sum;
      }
    }
  });
  if (source_.empty()) {
    for (size_t i = 0; i < n; ++i) graph_->add_tweights(static_cast<int>(i), src[i], snk[i]);
  } else {
    // add_tweights adds capacity; lifting both by the same amount keeps the additions
    // non-negative and leaves the minimum cut unchanged.
    for (size_t i = 0; i < n; ++i) {
      const double a = src[i] - source_[i], b = snk[i] - sink_[i];
      if (a == 0 && b == 0) continue;
      const double lift = std::max({0.0, -a, -b});
      graph_->add_tweights(static_cast<int>(i), a + lift, b + lift);
      graph_->mark_node(static_cast<int>(i));
    }
  }
  source_ = std::move(src);
  sink_ = std::move(snk);
}

double CutGraph::solve(bool reuse) {
  const double flow = graph_->maxflow(reuse && solved_);  // Boykov-Kolmogorov
  solved_ = true;
  return flow;
}

bool CutGraph::is_object(size_t i) const { return graph_->what_segment(static_cast<int>(i)) == Graph::SOURCE; }

size_t CutGraph::bytes() const {
  return nodes_.capacity() * sizeof(CutNode) + (source_.capacity() + sink_.capacity()) * sizeof(double) +
         (graph_ ? nodes_.size() * kMaxflowNodeBytes + 2 * edges_ * kMaxflowArcBytes : 0);
}

}  // namespace hv
