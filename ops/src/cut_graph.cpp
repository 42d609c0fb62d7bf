// One graph-cut window: kNN arcs, t-links and max-flow; see ops/src/cut_graph.h.
#include "ops/src/cut_graph.h"

#include <maxflow.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/task_group.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numeric>

#include "store/spatial/neighbour_grid.h"

namespace hv {
namespace {

constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();
// Capacities are whole numbers of quanta (2^-20 of an energy unit) held in doubles, so
// max-flow adds and subtracts them exactly: the labels (the nodes that cannot reach the
// sink in the residual graph, the same for every maximum flow) then do not depend on how
// the flow was found, and a refinement that reuses the search trees labels exactly as a
// fresh cut does. A hard constraint is 2^30 units: above any cut the graph can have (a
// cut of all t-links costs at most one unit a node), and three of them still exact.
constexpr double kQuanta = 1048576.0;  // 2^20 a unit
constexpr double kInf = 1073741824.0 * kQuanta;
double quantised(double energy) { return std::round(energy * kQuanta); }
constexpr size_t kMaxflowNodeBytes = 48,
                 kMaxflowArcBytes = 32;  // libmaxflow's node and arc, 64-bit, double caps

int intra_slots(const GraphCutOptions& o) { return o.k; }
int inter_slots(const GraphCutOptions& o) { return std::max(1, o.k / 2); }
int grid_slots(const GraphCutOptions& o) {
  return o.grid_arcs ? 2 : 0;
}  // the right and lower pixel

// Union-find over node indices, for counting the graph's connected components.
class Components {
 public:
  explicit Components(size_t n) : parent_(n) {
    std::iota(parent_.begin(), parent_.end(), uint32_t{0});
  }
  uint32_t find(uint32_t i) {
    while (parent_[i] != i) i = parent_[i] = parent_[parent_[i]];
    return i;
  }
  void join(uint32_t a, uint32_t b) {
    a = find(a), b = find(b);
    if (a != b) parent_[std::max(a, b)] = std::min(a, b);
  }

 private:
  std::vector<uint32_t> parent_;
};

}  // namespace

size_t cut_bytes_per_node(const GraphCutOptions& o) {
  const size_t slots = intra_slots(o) + inter_slots(o) + grid_slots(o);
  return sizeof(CutNode) + slots * (sizeof(uint32_t) + sizeof(float)) + kMaxflowNodeBytes +
         2 * sizeof(double) + slots * 2 * kMaxflowArcBytes + NeighbourGrid::kBytesPerPoint +
         NeighbourGrid::kBuildBytesPerPoint + 3 * sizeof(uint32_t) +
         1 /* id order, components, their sizes and seeds */;
}

CutGraph::CutGraph(std::vector<CutNode> nodes, std::vector<size_t> frame_begin)
    : nodes_(std::move(nodes)), frame_begin_(std::move(frame_begin)) {}

CutGraph::~CutGraph() = default;

void CutGraph::build(const GraphCutOptions& o, double units_per_metre,
                     const std::vector<Camera>& rig, GraphCutStats* stats) {
  const size_t n = nodes_.size();
  const int frames = static_cast<int>(frame_begin_.size()) - 1;
  const float r_i2 = static_cast<float>(std::pow(o.r_intra * units_per_metre, 2));
  const float r_t2 = static_cast<float>(std::pow(o.r_inter * units_per_metre, 2));
  // A grid a frame, cells of side >= r_I and >= r_T / 2 (so its queries reach one or two
  // cells each way), shared by the frames so that a cell of one names the same cube in the
  // next. The margin keeps a pair at exactly the radius within reach despite rounding.
  const double side =
      std::max({std::sqrt(double{r_i2}), std::sqrt(double{r_t2}) / 2, 1e-30}) * (1 + 1e-4);
  const int reach_i = std::max(1, static_cast<int>(std::ceil(std::sqrt(r_i2) / side)));
  const int reach_t = std::max(1, static_cast<int>(std::ceil(std::sqrt(r_t2) / side)));
  std::vector<NeighbourGrid> grids(frames);
  tbb::parallel_for(0, frames, [&](int f) {
    const size_t b = frame_begin_[f], e = frame_begin_[f + 1];
    grids[f] = NeighbourGrid(e > b ? nodes_[b].p : nullptr, sizeof(CutNode), e - b, side);
  });
  // An arc's weight, Eq. (6); a negative one is no arc, naming the rule that dropped it.
  constexpr float kDuplicate = -1.0f, kColour = -2.0f, kNormal = -3.0f, kJump = -4.0f,
                  kPending = -5.0f;
  // Its colour term by the colour distance's 766 values (the mean of three 8-bit
  // differences is their sum / 765), so an arc takes one exponential, not two.
  constexpr int kColourSteps = 3 * 255 + 1;
  std::vector<double> colour_term(kColourSteps);
  std::vector<uint8_t> colour_far(kColourSteps);
  for (int d = 0; d < kColourSteps; ++d) {
    const double dc = d / 765.0;
    colour_far[d] = dc > o.max_colour_diff;
    colour_term[d] = std::exp(-dc * dc / (2 * o.eta_c * o.eta_c));
  }
  auto smooth = [&](const CutNode& a, const CutNode& b) {
    const int d = std::abs(a.colour[0] - b.colour[0]) + std::abs(a.colour[1] - b.colour[1]) +
                  std::abs(a.colour[2] - b.colour[2]);
    if (colour_far[d]) return kColour;
    const double dn = 0.5 * (1.0 - a.n().dot(b.n()));
    if (dn > o.max_normal_diff) return kNormal;
    return static_cast<float>(colour_term[d] + std::exp(-dn * dn / (2 * o.eta_n * o.eta_n)));
  };
  // Pixel-grid neighbours: captured samples by provenance id (frame, camera, pixel).
  std::vector<uint32_t> by_id;
  if (o.grid_arcs) {
    by_id.resize(n);
    std::iota(by_id.begin(), by_id.end(), uint32_t{0});
    std::sort(by_id.begin(), by_id.end(),
              [&](uint32_t a, uint32_t b) { return nodes_[a].id < nodes_[b].id; });
  }
  auto node_of_id = [&](uint64_t id) {
    auto it = std::lower_bound(by_id.begin(), by_id.end(), id,
                               [&](uint32_t a, uint64_t v) { return nodes_[a].id < v; });
    return it != by_id.end() && nodes_[*it].id == id ? *it : kNone;
  };
  // The arc from captured sample a to the sample of the pixel `step` ids on (same frame
  // and camera), if its depth along the camera's rays is continuous.
  std::vector<Eigen::Vector3f> centres;
  for (const Camera& c : rig) centres.push_back(c.centre().cast<float>());
  auto grid_arc = [&](const CutNode& a, uint32_t c, uint64_t step, uint32_t* j, float* w) {
    *j = node_of_id(a.id + step);
    if (*j == kNone || nodes_[*j].frame != a.frame) return;
    const CutNode& b = nodes_[*j];
    const Eigen::Vector3f& centre = centres[c];
    const float da = (Eigen::Map<const Eigen::Vector3f>(a.p) - centre).norm();
    const float db = (Eigen::Map<const Eigen::Vector3f>(b.p) - centre).norm();
    *w = std::abs(da - db) > o.grid_discontinuity * da ? kJump : smooth(a, b);
  };
  const int ki = intra_slots(o), kt = inter_slots(o), kg = grid_slots(o), slots = ki + kt + kg;
  // Window indices (intra, inter, then grid) and arc weights (< 0: no arc), `slots` a
  // node; each node's are set by its frame's search, so the pages are first touched there,
  // in parallel.
  const std::unique_ptr<uint32_t[]> nbr(new uint32_t[n * slots]);
  const std::unique_ptr<float[]> w(new float[n * slots]);
  // Frame f's neighbours, in parallel over the cells of its grid: the candidates of a
  // cell's nodes in this frame and the next are found once for all of them.
  auto search = [&](int f) {
    const size_t b = frame_begin_[f], e = frame_begin_[f + 1];
    const bool next = f + 1 < frames && frame_begin_[f + 2] > frame_begin_[f + 1];
    const NeighbourGrid& grid = grids[f];
    tbb::parallel_for(
        tbb::blocked_range<size_t>(0, grid.cells(), 256), [&](const tbb::blocked_range<size_t>& r) {
          NeighbourGrid::Candidates intra, inter;
          std::vector<uint32_t> idx(std::max(ki + 1, kt));
          std::vector<float> d2(idx.size());
          for (size_t c = r.begin(); c != r.end(); ++c) {
            const NeighbourGrid::Cell cell = grid.cell(c);
            grid.gather(cell, reach_i, &intra);
            if (next) grids[f + 1].gather(cell, reach_t, &inter);
            for (size_t g = grid.cell_begin(c); g != grid.cell_begin(c + 1); ++g) {
              const size_t i = b + grid.point(g);
              const CutNode& a = nodes_[i];
              std::fill(&nbr[i * slots], &nbr[i * slots] + slots, kNone);
              std::fill(&w[i * slots], &w[i * slots] + slots, kDuplicate);
              // Intra-frame: the k nearest within r_I (the query returns the node itself too).
              const size_t want = std::min<size_t>(ki + 1, e - b);
              size_t got = want > 1 ? intra.knn_within(a.p, want, r_i2, idx.data(), d2.data()) : 0;
              int s = 0;
              for (size_t q = 0; q < got && s < ki; ++q) {
                const size_t j = b + idx[q];
                if (j == i) continue;
                nbr[i * slots + s] = static_cast<uint32_t>(j);
                w[i * slots + s] = kPending;  // weighed once the pair is known to be one arc
                ++s;
              }
              // The right and lower pixel of a captured sample (the left and upper are the
              // other ends of their arcs).
              if (kg > 0 && !(a.id & kIdMadeByEdit)) {
                const uint32_t c =
                    static_cast<uint32_t>(a.id >> kIdPixelBits) & (kIdMaxCameras - 1);
                const uint64_t pixel = a.id & (kIdMaxPixels - 1);
                const uint64_t width = c < rig.size() ? rig[c].width : 0,
                               height = c < rig.size() ? rig[c].height : 0;
                if (width > 0 && pixel % width + 1 < width) {
                  grid_arc(a, c, 1, &nbr[i * slots + ki + kt], &w[i * slots + ki + kt]);
                }
                if (width > 0 && pixel / width + 1 < height) {
                  grid_arc(a, c, width, &nbr[i * slots + ki + kt + 1], &w[i * slots + ki + kt + 1]);
                }
              }
              // Inter-frame: the k/2 nearest within r_T in frame t+1 (t-1 is the other side of
              // the same arcs).
              if (!next) continue;
              const size_t nb = frame_begin_[f + 1];
              got = inter.knn_within(a.p, std::min<size_t>(kt, frame_begin_[f + 2] - nb), r_t2,
                                     idx.data(), d2.data());
              s = ki;
              for (size_t q = 0; q < got; ++q) {
                const size_t j = nb + idx[q];
                nbr[i * slots + s] = static_cast<uint32_t>(j);
                w[i * slots + s] = smooth(a, nodes_[j]);
                ++s;
              }
            }
          }
        });
    // A pair joined twice (an intra pair found from both ends, or one that is also a grid
    // pair) is one arc: the grid arc, else the intra arc at the lower index. Both ends are
    // in frame f. Only the arcs kept are weighed, here (in the search a mutual pair was
    // weighed at both ends, and Eq. (6)'s exponentials were a quarter of the build).
    auto grid_pair = [&](size_t i, uint32_t j) {
      for (int g = ki + kt; g < slots; ++g) {
        if (nbr[i * slots + g] == j || nbr[static_cast<size_t>(j) * slots + g] == i) return true;
      }
      return false;
    };
    tbb::parallel_for(tbb::blocked_range<size_t>(b, e, 4096),
                      [&](const tbb::blocked_range<size_t>& r) {
                        for (size_t i = r.begin(); i != r.end(); ++i) {
                          for (int s = 0; s < ki; ++s) {
                            const uint32_t j = nbr[i * slots + s];
                            if (j == kNone) continue;
                            float& x = w[i * slots + s];
                            if (kg > 0 && grid_pair(i, j)) {
                              x = kDuplicate;
                              continue;
                            }
                            if (j < i) {
                              for (int q = 0; q < ki; ++q) {
                                if (nbr[static_cast<size_t>(j) * slots + q] == i) {
                                  x = kDuplicate;
                                  break;
                                }
                              }
                            }
                            if (x == kPending) x = smooth(nodes_[i], nodes_[j]);
                          }
                        }
                      });
  };
  // Frame f's arcs into libmaxflow's graph, in node order, and into the counts and the
  // components. Serial, so it runs beside the next frame's search.
  GraphCutStats st;
  Components parts(n);
  auto commit = [&](int f) {
    for (size_t i = frame_begin_[f]; i < frame_begin_[f + 1]; ++i) {
      for (int s = 0; s < slots; ++s) {
        const float x = w[i * slots + s];
        const uint32_t j = nbr[i * slots + s];
        if (x >= 0) {
          ++(s < ki ? st.intra_arcs : s < ki + kt ? st.inter_arcs : st.grid_arcs);
          parts.join(static_cast<uint32_t>(i), j);
          const double cap = quantised((s >= ki && s < ki + kt ? o.lambda_inter : o.lambda_intra) *
                                       x);  // lambda_I / lambda_T, Eq. (4)
          graph_->add_edge(static_cast<int>(i), static_cast<int>(j), cap, cap);
        } else if (j != kNone) {
          ++(x == kColour   ? st.dropped_colour
             : x == kNormal ? st.dropped_normal
             : x == kJump   ? st.dropped_jump
                            : st.duplicates);
        }
      }
    }
  };
  tbb::task_group pending;  // the commit of the frame before the one being searched
  size_t guess = 0;         // libmaxflow's arc array, made by the first commit
  for (int f = 0; f < frames; ++f) {
    search(f);
    grids[f] = NeighbourGrid();  // frame f + 1's search reads only its own and the next
    if (f == 0) {
      // The arc array is sized from the first frame's arcs a node (it grows, if short;
      // addresses beyond those written are never touched).
      const size_t b = frame_begin_[0], e = frame_begin_[1];
      const size_t made = tbb::parallel_reduce(
          tbb::blocked_range<size_t>(b * slots, e * slots, 1 << 16), size_t{0},
          [&](const tbb::blocked_range<size_t>& r, size_t c) {
            for (size_t i = r.begin(); i != r.end(); ++i) c += w[i] >= 0;
            return c;
          },
          std::plus<size_t>());
      const double per_node =
          e > b ? static_cast<double>(made) / (e - b) : ki / 2.0 + kt + kg / 2.0;
      guess = std::min(static_cast<size_t>(std::ceil(per_node * 1.05 * n)), n * slots) + 16;
    }
    pending.wait();
    pending.run([&, f] {
      if (f == 0) {
        graph_ = std::make_unique<Graph>(static_cast<int>(n), static_cast<int>(guess));
        if (n > 0)
          graph_->add_node(
              static_cast<int>(n));  // clears the node array: beside frame 1's search too
      }
      commit(f);
    });
  }
  pending.wait();
  if (!graph_) graph_ = std::make_unique<Graph>(static_cast<int>(n), 16);  // a window of no frames
  grids.clear();
  // Connected components, and those no stroke reaches (their labels are the GMMs' alone).
  std::vector<uint8_t> seeded(n, 0);
  std::vector<uint32_t> size(n, 0);
  for (size_t i = 0; i < n; ++i) {
    const uint32_t root = parts.find(static_cast<uint32_t>(i));
    seeded[root] |= nodes_[i].gamma != 0;
    ++size[root];
  }
  for (size_t i = 0; i < n; ++i) {
    if (parts.find(static_cast<uint32_t>(i)) != i) continue;
    ++st.components;
    if (!seeded[i]) ++st.unseeded_components, st.unseeded_nodes += size[i];
  }
  edges_ = st.intra_arcs + st.inter_arcs + st.grid_arcs;
  if (stats) stats->add_arcs(st);
}

void CutGraph::set_data_terms(const ColourGmm& object, const ColourGmm& background) {
  const size_t n = nodes_.size();
  std::vector<double> src(n), snk(n);
  // The source is S. A node cut to the sink side (N) pays its source capacity, so
  // cap_source = E_D(p = N) and cap_sink = E_D(p = S) (Sect. 4.4's table).
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4096),
                    [&](const tbb::blocked_range<size_t>& r) {
                      for (size_t i = r.begin(); i != r.end(); ++i) {
                        const CutNode& x = nodes_[i];
                        if (x.gamma > 0) {
                          src[i] = kInf, snk[i] = 0;
                        } else if (x.gamma < 0) {
                          src[i] = 0, snk[i] = kInf;
                        } else {
                          const double ds = object.neg_log_likelihood(x.c()),
                                       dn = background.neg_log_likelihood(x.c());  // Eq. (5)
                          const double sum = ds + dn > 0 ? ds + dn : 1.0;
                          src[i] = quantised(dn / sum), snk[i] = quantised(ds / sum);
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
  return flow / kQuanta;
}

bool CutGraph::is_object(size_t i) const {
  return graph_->what_segment(static_cast<int>(i)) == Graph::SOURCE;
}

size_t CutGraph::bytes() const {
  return nodes_.capacity() * sizeof(CutNode) +
         (source_.capacity() + sink_.capacity()) * sizeof(double) +
         (graph_ ? nodes_.size() * kMaxflowNodeBytes + 2 * edges_ * kMaxflowArcBytes : 0);
}

}  // namespace hv
