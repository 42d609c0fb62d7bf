#pragma once
// The graph of one graph-cut window (internal to ops/; paper Sect. 4.2-4.4): its nodes,
// the kNN arcs found in parallel, the libmaxflow graph and its solution. Built once, then
// solved; refinement changes t-links only and re-solves reusing the search trees
// (libmaxflow's reuse_trees, after Kohli and Torr's dynamic graph cuts).
//
// Determinism: neighbours are searched in parallel but stored per node, and the arcs are
// added in node order, so the graph (and so the cut) does not depend on the thread count.

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "ops/graphcut.h"
#include "ops/src/gmm.h"
#include "store/model/camera.h"

namespace maxflow {
template <typename captype, typename tcaptype, typename flowtype>
class Graph;
}

namespace hv {

// 48 bytes: a window holds a million of these, and the neighbour grids copy their positions.
struct CutNode {
  float p[3];
  float t;
  float normal[3];
  int frame;
  uint64_t id;
  uint8_t colour[3];  // 8-bit, as stored
  int8_t gamma;       // +1 object (S), -1 background (N), 0 unlabelled
  uint16_t camera;

  Eigen::Vector3d c() const {
    return Eigen::Vector3d(colour[0], colour[1], colour[2]) / 255.0;
  }  // in [0,1]
  Eigen::Vector3d n() const { return Eigen::Vector3d(normal[0], normal[1], normal[2]); }
};
static_assert(sizeof(CutNode) == 48);

// Upper bound on the bytes a window holds per node while it is built and solved, for
// planning windows under a budget: the node, its neighbour slots, the maxflow node and
// its worst-case arcs.
size_t cut_bytes_per_node(const GraphCutOptions& o);

class CutGraph {
 public:
  // `frame_begin` holds, per frame of the window, the index of its first node, then the end.
  CutGraph(std::vector<CutNode> nodes, std::vector<size_t> frame_begin);
  ~CutGraph();

  // kNN arcs within r_I (same frame) and r_T (next frame), and pixel-grid arcs between
  // captured samples of neighbouring pixels of one camera (`rig`, indexed as
  // Hypersurfel::camera) where depth is continuous; Eq. (6) weights. Adds the arcs made,
  // those each rule dropped and the graph's connected components to `stats`.
  void build(const GraphCutOptions& o, double units_per_metre, const std::vector<Camera>& rig,
             GraphCutStats* stats);
  // Sets the t-links from the GMMs and the nodes' gamma (Eq. 5 normalised, the table of
  // Sect. 4.4; hard constraints for labelled nodes). A later call changes only the t-links
  // that differ, marking their nodes for the next solve.
  void set_data_terms(const ColourGmm& object, const ColourGmm& background);
  // Max-flow; `reuse` keeps the search trees of the previous solve (after set_data_terms).
  double solve(bool reuse);
  bool is_object(size_t i) const;

  std::vector<CutNode>& nodes() { return nodes_; }
  const std::vector<CutNode>& nodes() const { return nodes_; }
  const std::vector<size_t>& frame_begin() const { return frame_begin_; }
  size_t bytes() const;  // what the window holds now

 private:
  using Graph = maxflow::Graph<double, double, double>;
  std::vector<CutNode> nodes_;
  std::vector<size_t> frame_begin_;
  std::unique_ptr<Graph> graph_;
  std::vector<double> source_, sink_;  // the t-link capacities set so far
  uint64_t edges_ = 0;
  bool solved_ = false;
};

}  // namespace hv
