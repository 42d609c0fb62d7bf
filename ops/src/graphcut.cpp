// 4D graph-cut object selection (Sect. 4.2-4.4): reading the ROI, the GMMs, planning
// temporal windows and committing their labels; see ops/graphcut.h. One window's graph is
// ops/src/cut_graph.cpp.
#include "ops/graphcut.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>

#include "ops/slice.h"
#include "ops/slice_reader.h"
#include "ops/src/cut_graph.h"
#include "ops/src/gmm.h"

namespace hv {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// The colours the GMMs are fitted to: every stroke sample, or every m-th once there are
// more than kMax (m doubling), in reading order; so a whole and a windowed cut fit the same.
class SeedColours {
 public:
  void add(const Eigen::Vector3d& c) {
    if (seen_++ % stride_ != 0) return;
    colours_.push_back(c);
    if (colours_.size() < kMax) return;
    size_t w = 0;
    for (size_t r = 0; r < colours_.size(); r += 2) colours_[w++] = colours_[r];
    colours_.resize(w);
    stride_ *= 2;
  }
  uint64_t count() const { return seen_; }
  const std::vector<Eigen::Vector3d>& colours() const { return colours_; }

 private:
  static constexpr size_t kMax = size_t{1} << 20;
  std::vector<Eigen::Vector3d> colours_;
  uint64_t seen_ = 0, stride_ = 1;
};

// Samples under each stroke, in the region of interest.
struct StrokeCounts {
  std::vector<uint64_t> object, background;
};

// Hard-constraint paint of a sample: object paint wins a tie. Counts the strokes holding
// it into `counts`, if given.
int8_t paint(const Hypersurfel& h, const Region& object, const Region& background,
             StrokeCounts* counts) {
  const int so = object.stroke_of(h), sb = so >= 0 && !counts ? -1 : background.stroke_of(h);
  if (counts && so >= 0) ++counts->object[so];
  if (counts && sb >= 0) ++counts->background[sb];
  return so >= 0 ? 1 : sb >= 0 ? -1 : 0;
}

// code[i] = paint_one(i, counts of the chunk) for i < n, in parallel chunks each counting
// its own strokes, which are then added to `counts` (if given) in chunk order.
template <typename PaintOne>
void paint_chunks(size_t n, const PaintOne& paint_one, StrokeCounts* counts, int8_t* code) {
  constexpr size_t kGrain = 8192;
  const size_t chunks = (n + kGrain - 1) / kGrain;
  std::vector<StrokeCounts> part(counts ? chunks : 0);
  tbb::parallel_for(size_t{0}, chunks, [&](size_t c) {
    StrokeCounts* pc = counts ? &part[c] : nullptr;
    if (pc) {
      pc->object.assign(counts->object.size(), 0);
      pc->background.assign(counts->background.size(), 0);
    }
    for (size_t i = c * kGrain; i < std::min(n, (c + 1) * kGrain); ++i) code[i] = paint_one(i, pc);
  });
  for (const StrokeCounts& pc : part) {
    for (size_t k = 0; k < pc.object.size(); ++k) counts->object[k] += pc.object[k];
    for (size_t k = 0; k < pc.background.size(); ++k) counts->background[k] += pc.background[k];
  }
}

constexpr int8_t kOutside = -2;  // read_frame: a sample outside the ROI

// Appends the ROI's samples of `frame` as nodes; only tiles the ROI may touch are read.
Status read_frame(const Store& store, const Region& roi, const Region& object,
                  const Region& background, int frame, std::vector<CutNode>* out,
                  StrokeCounts* counts = nullptr) {
  std::vector<Hypersurfel> s;
  HV_RETURN_IF_ERROR(read_slice_surfels(
      store, Hyperslice::time_range(frame, frame, store.options().grid.fps),
      [&](const Bounds4& b) { return roi.may_touch(b); }, &s, nullptr));
  std::vector<int8_t> code(s.size());
  paint_chunks(
      s.size(),
      [&](size_t i, StrokeCounts* pc) {
        return roi.contains(s[i]) ? paint(s[i], object, background, pc) : kOutside;
      },
      counts, code.data());
  const size_t kept =
      s.size() - static_cast<size_t>(std::count(code.begin(), code.end(), kOutside));
  if (out->capacity() < out->size() + kept)
    out->reserve(std::max(2 * out->capacity(), out->size() + kept));
  for (size_t i = 0; i < s.size(); ++i) {
    if (code[i] == kOutside) continue;
    const Hypersurfel& h = s[i];
    CutNode n;
    std::copy(h.position, h.position + 3, n.p);
    n.t = h.t;
    std::copy(h.normal, h.normal + 3, n.normal);
    std::copy(h.colour, h.colour + 3, n.colour);
    n.frame = frame;
    n.gamma = code[i];
    n.camera = h.camera;
    n.id = sample_id(h);
    out->push_back(n);
  }
  return Status::ok();
}

// The object (S) and background (N) colour models, Eq. (5), fitted side by side.
void fit_models(const SeedColours& s, const SeedColours& n, int components, ColourGmm* gs,
                ColourGmm* gn) {
  tbb::parallel_invoke([&] { gs->fit(s.colours(), components); },
                       [&] { gn->fit(n.colours(), components); });
}

// An error about one part of the cut's input (CutPart), said in `*failed` if given.
Status input_error(CutPart part, const std::string& why, CutPart* failed) {
  if (failed) *failed = part;
  return Status::invalid_argument(why);
}

// Each side needs seeds; a stroke that touches no sample adds none and is no error.
Status check_seeds(const SeedColours& s, const SeedColours& n, uint64_t nodes,
                   const GraphCutOptions& o, CutPart* failed) {
  if (nodes == 0)
    return input_error(CutPart::kRoi, "the region of interest holds no samples", failed);
  if (s.count() == 0) {
    return input_error(CutPart::kObject,
                       "no object stroke touches a sample in the region of interest", failed);
  }
  if (n.count() == 0) {
    return input_error(CutPart::kBackground,
                       "no background stroke touches a sample in the region of interest", failed);
  }
  for (auto [count, part] : {std::pair<uint64_t, CutPart>{s.count(), CutPart::kObject},
                             {n.count(), CutPart::kBackground}}) {
    if (count < static_cast<uint64_t>(o.gmm_components)) {
      return input_error(part,
                         "the strokes cover " + std::to_string(count) +
                             " samples, fewer than the " + std::to_string(o.gmm_components) +
                             " GMM components",
                         failed);
    }
  }
  return Status::ok();
}

// The first pass over the ROI: nodes per frame and the stroke colours; the nodes
// themselves too, while they fit one window.
struct Survey {
  std::vector<uint64_t> per_frame;
  StrokeCounts strokes;
  SeedColours object, background;
  bool whole = true;
  std::vector<CutNode> nodes;
  std::vector<size_t> frame_begin;
  CutPart failed = CutPart::kNone;  // with an error: the input it is about
};

// Busy "cancelled" when the cut's caller asks it to stop (GraphCutOptions::cancelled).
Status check_cancelled(const GraphCutOptions& o) {
  return o.cancelled && o.cancelled()
             ? Status::busy("cancelled: the graph cut was stopped before it finished")
             : Status::ok();
}

Status survey(const Store& store, const Region& roi, const Region& object, const Region& background,
              const GraphCutOptions& o, uint64_t max_nodes, Survey* out,
              const CutProgress& progress = nullptr) {
  std::vector<CutNode> frame;
  uint64_t total = 0;
  out->strokes.object.assign(object.strokes(), 0);
  out->strokes.background.assign(background.strokes(), 0);
  if (progress)
    progress("reading", 0,
             o.last_frame - o.first_frame + 1);  // each part's clock starts with its work
  for (int f = o.first_frame; f <= o.last_frame; ++f) {
    // While the ROI fits one window its frames are read straight into the window's nodes.
    std::vector<CutNode>* into = out->whole ? &out->nodes : &frame;
    if (!out->whole) frame.clear();
    const size_t begin = into->size();
    HV_RETURN_IF_ERROR(check_cancelled(o));
    HV_RETURN_IF_ERROR(read_frame(store, roi, object, background, f, into, &out->strokes));
    out->per_frame.push_back(into->size() - begin);
    total += into->size() - begin;
    for (size_t i = begin; i < into->size(); ++i) {
      const CutNode& n = (*into)[i];
      if (n.gamma > 0) out->object.add(n.c());
      if (n.gamma < 0) out->background.add(n.c());
    }
    if (out->whole && total > max_nodes) {
      out->whole = false;
      std::vector<CutNode>().swap(out->nodes);
      out->frame_begin.clear();
    }
    if (out->whole) out->frame_begin.push_back(begin);
    if (progress) progress("reading", f - o.first_frame + 1, o.last_frame - o.first_frame + 1);
  }
  if (out->whole) {
    out->frame_begin.push_back(out->nodes.size());
    out->nodes.shrink_to_fit();  // the window's budget counts each node once
  }
  return check_seeds(out->object, out->background, total, o, &out->failed);
}

uint64_t max_nodes_of(const GraphCutOptions& o) {
  return o.max_graph_bytes == 0 ? std::numeric_limits<uint64_t>::max()
                                : o.max_graph_bytes / graphcut_bytes_per_node(o);
}

// Builds and solves one window, adding to `st`.
Status solve_window(CutGraph* g, const ColourGmm& gs, const ColourGmm& gn, const GraphCutOptions& o,
                    const Store& store, GraphCutStats* st) {
  HV_RETURN_IF_ERROR(check_cancelled(o));
  const auto t0 = Clock::now();
  g->build(o, store.options().units_per_metre, store.rig(), st);
  g->set_data_terms(gs, gn);
  HV_RETURN_IF_ERROR(check_cancelled(o));
  const auto t1 = Clock::now();
  st->flow += g->solve(false);
  st->build_seconds += std::chrono::duration<double>(t1 - t0).count();
  st->solve_seconds += since(t1);
  ++st->windows;
  st->max_window_nodes = std::max<uint64_t>(st->max_window_nodes, g->nodes().size());
  st->max_window_bytes = std::max(st->max_window_bytes, g->bytes());
  return check_cancelled(o);
}

// Sends the labels of window frames [a, b] to `sink`; window frame 0 is frame `first`.
Status emit(const CutGraph& g, int first, int a, int b, const CutFrameSink& sink,
            GraphCutStats* st) {
  std::vector<uint64_t> ids;
  for (int f = a; f <= b; ++f) {
    ids.clear();
    for (size_t i = g.frame_begin()[f]; i < g.frame_begin()[f + 1]; ++i) {
      if (g.is_object(i)) ids.push_back(g.nodes()[i].id);
    }
    st->selected += ids.size();
    HV_RETURN_IF_ERROR(sink(first + f, ids));
  }
  return Status::ok();
}

}  // namespace

size_t graphcut_bytes_per_node(const GraphCutOptions& o) { return cut_bytes_per_node(o); }

void GraphCutStats::add_arcs(const GraphCutStats& o) {
  intra_arcs += o.intra_arcs, inter_arcs += o.inter_arcs, grid_arcs += o.grid_arcs;
  dropped_colour += o.dropped_colour, dropped_normal += o.dropped_normal,
      dropped_jump += o.dropped_jump;
  duplicates += o.duplicates;
  components += o.components, unseeded_components += o.unseeded_components,
      unseeded_nodes += o.unseeded_nodes;
}

uint64_t sample_id(const Hypersurfel& s) { return s.id; }

IdRegion::IdRegion(std::vector<uint64_t> ids) : ids_(std::move(ids)) {
  std::sort(ids_.begin(), ids_.end());
}

bool IdRegion::contains(const Hypersurfel& s) const {
  return std::binary_search(ids_.begin(), ids_.end(), sample_id(s));
}

namespace {

// graphcut_select, and GraphCutSession::start (`whole_only`: a ROI that needs windows is
// OutOfMemory, found by the survey before any window is built).
Status cut_roi(const Store& store, const Region& roi, const Region& object,
               const Region& background, const GraphCutOptions& o, const CutFrameSink& sink,
               GraphCutStats* stats, const CutProgress& progress,
               std::unique_ptr<GraphCutSession>* keep, bool whole_only) {
  if (keep) keep->reset();
  GraphCutStats st;
  const auto t0 = Clock::now();
  const uint64_t max_nodes = max_nodes_of(o);
  Survey sv;
  const Status surveyed = survey(store, roi, object, background, o, max_nodes, &sv, progress);
  if (!surveyed.is_ok()) {
    if (stats) stats->failed_part = sv.failed;
    return surveyed;
  }
  if (!sv.whole && whole_only) {
    if (stats) stats->failed_part = CutPart::kRoi;
    return Status::out_of_memory("the region of interest does not fit one graph-cut window of " +
                                 std::to_string(o.max_graph_bytes >> 20) + " MiB");
  }
  st.nodes = std::accumulate(sv.per_frame.begin(), sv.per_frame.end(), uint64_t{0});
  st.object_seeds = sv.object.count();
  st.background_seeds = sv.background.count();
  st.object_stroke_samples = sv.strokes.object;
  st.background_stroke_samples = sv.strokes.background;
  const int frames = o.last_frame - o.first_frame + 1;
  if (progress) progress("cutting", 0, frames);
  ColourGmm gs, gn;
  fit_models(sv.object, sv.background, o.gmm_components, &gs, &gn);
  st.build_seconds += since(t0);
  if (sv.whole) {
    auto g = std::make_unique<CutGraph>(std::move(sv.nodes), std::move(sv.frame_begin));
    HV_RETURN_IF_ERROR(solve_window(g.get(), gs, gn, o, store, &st));
    HV_RETURN_IF_ERROR(emit(*g, o.first_frame, 0, frames - 1, sink, &st));
    if (progress) progress("cutting", frames, frames);
    if (stats) *stats = st;
    if (keep) *keep = std::make_unique<GraphCutSession>(std::move(g), o, st);
    return Status::ok();
  }
  // Windows [a, b] in ROI frame indices; the first commits [a, b - overlap], the others
  // (a being the previous seam) [a + 1, b - overlap], the last through b.
  std::vector<int8_t> seam;  // labels of frame a's nodes, in reading order
  bool has_seam = false;     // every window but the first
  for (int a = 0; a < frames;) {
    int b = a;
    uint64_t sum = sv.per_frame[a];
    while (b + 1 < frames && sum + sv.per_frame[b + 1] <= max_nodes) sum += sv.per_frame[++b];
    const bool last = b == frames - 1;
    const int commit_to = last ? b : b - o.window_overlap;
    const int commit_from = has_seam ? a + 1 : a;
    if (commit_to < commit_from) {
      const int need_to = std::min(frames - 1, commit_from + o.window_overlap);
      const uint64_t need = std::accumulate(sv.per_frame.begin() + a,
                                            sv.per_frame.begin() + need_to + 1, uint64_t{0});
      return input_error(CutPart::kRoi,
                         "a graph-cut window may hold " + std::to_string(max_nodes) + " nodes (" +
                             std::to_string(o.max_graph_bytes >> 20) + " MiB), but frames " +
                             std::to_string(o.first_frame + a) + "-" +
                             std::to_string(o.first_frame + need_to) + " need " +
                             std::to_string(need) + "; give the job more --mem",
                         stats ? &stats->failed_part : nullptr);
    }
    std::vector<CutNode> nodes;
    std::vector<size_t> begin;
    nodes.reserve(sum);
    for (int f = a; f <= b; ++f) {
      begin.push_back(nodes.size());
      HV_RETURN_IF_ERROR(read_frame(store, roi, object, background, o.first_frame + f, &nodes));
    }
    begin.push_back(nodes.size());
    if (has_seam) {
      // The seam: the previous window's labels, as hard constraints.
      if (begin[1] - begin[0] != seam.size()) {
        return Status::corruption("frame " + std::to_string(o.first_frame + a) +
                                  " read differently twice");
      }
      for (size_t i = 0; i < seam.size(); ++i) nodes[i].gamma = seam[i];
    }
    CutGraph g(std::move(nodes), std::move(begin));
    HV_RETURN_IF_ERROR(solve_window(&g, gs, gn, o, store, &st));
    HV_RETURN_IF_ERROR(emit(g, o.first_frame + a, commit_from - a, commit_to - a, sink, &st));
    if (progress) progress("cutting", commit_to + 1, frames);  // frames [0, commit_to] are final
    if (last) break;
    seam.clear();
    const int s = commit_to - a;
    for (size_t i = g.frame_begin()[s]; i < g.frame_begin()[s + 1]; ++i)
      seam.push_back(g.is_object(i) ? 1 : -1);
    a = commit_to;
    has_seam = true;
  }
  if (stats) *stats = st;
  return Status::ok();
}

}  // namespace

Status graphcut_select(const Store& store, const Region& roi, const Region& object,
                       const Region& background, const GraphCutOptions& o, const CutFrameSink& sink,
                       GraphCutStats* stats, const CutProgress& progress,
                       std::unique_ptr<GraphCutSession>* keep) {
  return cut_roi(store, roi, object, background, o, sink, stats, progress, keep, false);
}

Status graphcut_select(const Store& store, const Region& roi, const Region& object,
                       const Region& background, const GraphCutOptions& o,
                       std::vector<uint64_t>* selected, GraphCutStats* stats) {
  selected->clear();
  return graphcut_select(
      store, roi, object, background, o,
      [&](int, const std::vector<uint64_t>& ids) {
        selected->insert(selected->end(), ids.begin(), ids.end());
        return Status::ok();
      },
      stats);
}

GraphCutSession::GraphCutSession(std::unique_ptr<CutGraph> graph, const GraphCutOptions& options,
                                 const GraphCutStats& stats)
    : graph_(std::move(graph)), options_(options), stats_(stats) {
  options_.cancelled = nullptr;  // the caller's, which may not outlive the cut
}

Status GraphCutSession::start(const Store& store, const Region& roi, const Region& object,
                              const Region& background, const GraphCutOptions& o,
                              std::unique_ptr<GraphCutSession>* out, CutPart* failed,
                              const CutProgress& progress) {
  GraphCutStats st;
  const Status r = cut_roi(
      store, roi, object, background, o,
      [](int, const std::vector<uint64_t>&) { return Status::ok(); }, &st, progress, out, true);
  if (!r.is_ok() && failed) *failed = st.failed_part;
  return r;
}

GraphCutSession::~GraphCutSession() = default;

Status GraphCutSession::refine(const Region& object, const Region& background, CutPart* failed) {
  const auto t0 = Clock::now();
  std::vector<CutNode>& nodes = graph_->nodes();
  // Every node painted anew by these strokes alone, as the survey paints what it reads.
  StrokeCounts counts;
  counts.object.assign(object.strokes(), 0);
  counts.background.assign(background.strokes(), 0);
  std::vector<int8_t> code(nodes.size());
  paint_chunks(
      nodes.size(),
      [&](size_t i, StrokeCounts* pc) {
        const CutNode& n = nodes[i];
        Hypersurfel h{};  // what a region may test: all the node keeps of its sample
        std::copy(n.p, n.p + 3, h.position);
        h.t = n.t;
        std::copy(n.normal, n.normal + 3, h.normal);
        std::copy(n.colour, n.colour + 3, h.colour);
        h.camera = n.camera;
        h.id = n.id;
        return paint(h, object, background, pc);
      },
      &counts, code.data());
  SeedColours cs, cn;  // in reading order, as the survey adds them
  for (size_t i = 0; i < nodes.size(); ++i) {
    if (code[i] > 0) cs.add(nodes[i].c());
    if (code[i] < 0) cn.add(nodes[i].c());
  }
  HV_RETURN_IF_ERROR(check_seeds(cs, cn, nodes.size(), options_, failed));
  for (size_t i = 0; i < nodes.size(); ++i) nodes[i].gamma = code[i];
  ColourGmm gs, gn;
  fit_models(cs, cn, options_.gmm_components, &gs, &gn);
  graph_->set_data_terms(gs, gn);
  const auto t1 = Clock::now();
  stats_.flow = graph_->solve(true);
  stats_.build_seconds = std::chrono::duration<double>(t1 - t0).count();
  stats_.solve_seconds = since(t1);
  stats_.object_seeds = cs.count();
  stats_.background_seeds = cn.count();
  stats_.object_stroke_samples = std::move(counts.object);
  stats_.background_stroke_samples = std::move(counts.background);
  count_selected();
  return Status::ok();
}

void GraphCutSession::count_selected() {
  stats_.selected = 0;
  for (size_t i = 0; i < graph_->nodes().size(); ++i) stats_.selected += graph_->is_object(i);
}

void GraphCutSession::selected(std::vector<uint64_t>* ids) const {
  ids->clear();
  for (size_t i = 0; i < graph_->nodes().size(); ++i) {
    if (graph_->is_object(i)) ids->push_back(graph_->nodes()[i].id);
  }
}

Status GraphCutSession::labels(const CutFrameSink& sink) const {
  GraphCutStats st;  // emit's count, already in stats_
  return emit(*graph_, options_.first_frame, 0, options_.last_frame - options_.first_frame, sink,
              &st);
}

Status gmm_only_select(const Store& store, const Region& roi, const Region& object,
                       const Region& background, const GraphCutOptions& o,
                       std::vector<uint64_t>* selected) {
  GraphCutOptions whole = o;
  whole.max_graph_bytes = 0;
  Survey sv;
  HV_RETURN_IF_ERROR(
      survey(store, roi, object, background, whole, std::numeric_limits<uint64_t>::max(), &sv));
  ColourGmm gs, gn;
  fit_models(sv.object, sv.background, o.gmm_components, &gs, &gn);
  selected->clear();
  for (const CutNode& x : sv.nodes) {
    const bool s = x.gamma > 0 ||
                   (x.gamma == 0 && gs.neg_log_likelihood(x.c()) < gn.neg_log_likelihood(x.c()));
    if (s) selected->push_back(x.id);
  }
  return Status::ok();
}

}  // namespace hv
