#pragma once
// 4D graph-cut object selection (paper Sect. 4.2-4.4).
//
// Nodes are the samples inside a region of interest (green paint) over a frame range.
// Samples inside the object strokes (S, red) or background strokes (N, blue) are hard
// constraints. Intra-frame arcs join each node to its k nearest neighbours within r_I in
// the same frame; inter-frame arcs to its k/2 nearest within r_T in the next frame; a pair
// whose colour or normal difference exceeds the threshold gets no arc. The energy is
// Eq. (4): data terms from two K-component colour GMMs fitted to the S and N samples
// (Eq. 5, normalised as in the table of Sect. 4.4) plus lambda_I / lambda_T times the
// smoothness term of Eq. (6) on the arcs. It is minimised exactly with Boykov-Kolmogorov
// max-flow (libmaxflow).
//
// The colour difference of two samples is the mean absolute difference of their RGB in
// [0, 1]; the normal difference (1 - n_i . n_j) / 2: both in [0, 1] (0.1 is about 37
// degrees between normals).
//
// Longer than memory: when the ROI's graph would exceed max_graph_bytes, the frames are cut
// in overlapping temporal windows, in order. Each window but the first starts with the
// last frame the previous one committed (its seam), whose labels enter as hard
// constraints; the window_overlap frames after a window's committed part are solved again
// by the next, with more of the future in view. The GMMs are fitted once, on the strokes
// of the whole ROI, so a ROI that fits is one window and its cut is the whole-graph cut.
//
// Refinement (Fig. 6): a GraphCutSession keeps its graph; other strokes change only
// t-links, and max-flow restarts from the previous search trees. Its labels are a fresh
// cut's, bit for bit.
//
// Threads: neighbour search and data terms run under TBB; the result does not depend on
// the thread count.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "ops/select.h"
#include "store/store.h"

namespace hv {

struct GraphCutOptions {
  double r_intra = 0.02;  // metres (scaled by the store's units_per_metre)
  double r_inter = 0.04;
  int k = 8;
  double max_colour_diff = 0.1;
  double max_normal_diff = 0.1;
  double eta_c = 0.08;
  double eta_n = 0.12;
  double lambda_intra = 1.0;
  double lambda_inter = 1.0;
  int gmm_components = 5;
  int first_frame = 0, last_frame = 0;
  size_t max_graph_bytes = 0;  // a window's graph at most (0: no limit, one window)
  int window_overlap = 2;      // frames re-solved after each seam
  // Pixel-grid arcs: each captured sample is also joined to the samples of its right and
  // lower pixel in the same camera and frame, unless their distances from that camera
  // differ by more than grid_discontinuity of its own (the ingest's --discontinuity).
  // Depth quantised in layers (8-bit inverse depth) leaves k nearest neighbours in 3D
  // on one layer; the grid joins the layers of a surface.
  bool grid_arcs = false;
  double grid_discontinuity = 0.05;
  // Asked between the cut's parts (each frame read, each window's graph built, each
  // window solved; one max-flow itself runs to its end); true stops the cut with
  // Status::busy("cancelled ..."), having written nothing. Empty: never.
  std::function<bool()> cancelled;
};

// The part of a cut's input an error is about, so that a front end names its own option or
// stroke: the error's message says what is wrong with it without naming it.
enum class CutPart { kNone, kRoi, kObject, kBackground };

struct GraphCutStats {
  uint64_t nodes = 0, object_seeds = 0, background_seeds = 0;
  // Samples in the ROI under each stroke (Region::stroke_of). A stroke with none adds no
  // seed (a front end warns); only a side with no seed at all is an error.
  std::vector<uint64_t> object_stroke_samples, background_stroke_samples;
  CutPart failed_part = CutPart::kNone;                    // with an error: the input it is about
  uint64_t intra_arcs = 0, inter_arcs = 0, grid_arcs = 0;  // arcs made, by kind
  // Neighbour pairs left without an arc, by the rule that dropped them (a pair found twice
  // is one arc: the duplicates).
  uint64_t dropped_colour = 0, dropped_normal = 0, dropped_jump = 0, duplicates = 0;
  // Connected components of the graph (summed over windows), and those no stroke
  // reaches: their labels come from the colour models alone.
  uint64_t components = 0, unseeded_components = 0, unseeded_nodes = 0;
  uint64_t selected = 0;
  double flow = 0;  // summed over windows
  double build_seconds = 0, solve_seconds = 0;
  int windows = 0;
  uint64_t max_window_nodes = 0;
  size_t max_window_bytes = 0;  // what the largest window held (nodes, arcs, t-links)

  void add_arcs(const GraphCutStats& o);  // the arc, drop and component counts
};

// The planning bound on a window's bytes per node (GraphCutOptions::max_graph_bytes).
size_t graphcut_bytes_per_node(const GraphCutOptions& options);

// A sample's identity (Hypersurfel::id): stable under edits, unique in a store.
uint64_t sample_id(const Hypersurfel& s);

// Computes the object labels; *selected receives the ids of the samples labelled S.
// Errors (no S or no N sample, an empty ROI, fewer samples than GMM components, a ROI too
// large for the memory) set stats->failed_part to the input at fault.
Status graphcut_select(const Store& store, const Region& roi, const Region& object,
                       const Region& background, const GraphCutOptions& options,
                       std::vector<uint64_t>* selected, GraphCutStats* stats);

// The same, out of core: the labels go to `sink` frame by frame, in increasing frame
// order, as the windows commit them (the ids of the frame's samples labelled S). An
// error from the sink stops the cut and is returned.
// `progress`, if given, hears how far the cut is, on the calling thread: the frames
// read by the first pass ("reading"), then the frames whose labels are final ("cutting"),
// `done` of `total` each, starting with 0 as the part begins.
// `keep`, if given, receives the cut's graph as a session to refine (GraphCutSession)
// when the ROI fits one window, and null when it is cut in windows.
class GraphCutSession;
using CutFrameSink = std::function<Status(int frame, const std::vector<uint64_t>& object_ids)>;
using CutProgress = std::function<void(const char* phase, int done, int total)>;
Status graphcut_select(const Store& store, const Region& roi, const Region& object,
                       const Region& background, const GraphCutOptions& options,
                       const CutFrameSink& sink, GraphCutStats* stats,
                       const CutProgress& progress = nullptr,
                       std::unique_ptr<GraphCutSession>* keep = nullptr);

// Interactive refinement (Fig. 6) over one window held in memory. A refinement re-cuts
// the same graph with another set of strokes, reusing its search trees, and labels
// exactly as a fresh graphcut_select of the same ROI and strokes does (the capacities are
// whole quanta, so the labels do not depend on how the maximum flow was found).
class CutGraph;
class GraphCutSession {
 public:
  // Builds the graph and solves it once: the labels of graphcut_select when the ROI fits
  // one window (max_graph_bytes); a ROI that does not is OutOfMemory (failed = kRoi).
  // `failed`, if given, receives the part of the input an error is about; `progress`
  // hears the survey as graphcut_select's does.
  static Status start(const Store& store, const Region& roi, const Region& object,
                      const Region& background, const GraphCutOptions& options,
                      std::unique_ptr<GraphCutSession>* out, CutPart* failed = nullptr,
                      const CutProgress& progress = nullptr);
  // A solved graph with the options and figures of its cut (graphcut_select's `keep`).
  GraphCutSession(std::unique_ptr<CutGraph> graph, const GraphCutOptions& options,
                  const GraphCutStats& stats);
  ~GraphCutSession();
  // Cuts again with these strokes, all of them (strokes of an earlier cut that are not
  // given again no longer hold): each node is painted anew, both GMMs are refitted on the
  // seeds and the changed t-links are solved from the previous search trees. The regions
  // see each node's position, time, normal, camera, colour and id. On an error the
  // session is in no state to use again.
  Status refine(const Region& object, const Region& background, CutPart* failed = nullptr);
  void selected(std::vector<uint64_t>* ids) const;
  // The labels frame by frame, in increasing frame order, as graphcut_select's sink hears them.
  Status labels(const CutFrameSink& sink) const;
  // The last cut's figures; solve_seconds, build_seconds (the t-links and GMMs of a
  // refinement) and the stroke counts are the last cut's own.
  const GraphCutStats& stats() const { return stats_; }

 private:
  void count_selected();
  std::unique_ptr<CutGraph> graph_;
  GraphCutOptions options_;
  GraphCutStats stats_;
};

// A region holding exactly the samples whose ids are listed (to write a cut back).
class IdRegion : public Region {
 public:
  explicit IdRegion(std::vector<uint64_t> ids);
  bool contains(const Hypersurfel& s) const override;
  bool may_touch(const Bounds4&) const override { return true; }

 private:
  std::vector<uint64_t> ids_;  // sorted
};

// Colour-only baseline (no graph): each ROI sample goes to the GMM it is likelier under.
Status gmm_only_select(const Store& store, const Region& roi, const Region& object,
                       const Region& background, const GraphCutOptions& options,
                       std::vector<uint64_t>* selected);

}  // namespace hv
