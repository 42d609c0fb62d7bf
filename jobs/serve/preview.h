#pragma once
// What hv serve shows: a frame of the store through a capture camera or a virtual one,
// rendered by render.splat's own code (the pixels `hv run` writes for the same step), as
// PNG bytes, plain or as one of the editor's views (selection overlay, selection mask,
// depth, object ids). Holds the store open read-only with a tile cache and the last
// frame's slice, both inside the memory it is given.

#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "ingest/capture.h"
#include "jobs/job.h"
#include "jobs/src/operator.h"
#include "ops/edit.h"
#include "ops/slice.h"
#include "store/base/status.h"
#include "store/store.h"

namespace hv {

// A view as a render.splat step gives it: a capture camera by name (its intrinsics
// rescaled to width x height), or a virtual camera by matrices (camera = "matrix").
struct ViewSpec {
  std::string camera;                   // a capture camera's name; "" = the matrices below
  std::vector<double> K;                // 9, row-major, pixels of width x height
  std::vector<double> world_to_camera;  // 12, row-major [R|t] (x right, y down, z forward)
  int width = 0, height = 0;            // 0 with a capture camera: its own size
};

// The oblique space-time slice of a line drawn in a capture camera's view (Sect. 3.2,
// ops.slice kind = "line"), shown through a camera that frames it (render.splat "auto").
struct LineSliceSpec {
  std::string camera;                       // the capture camera the line is drawn in
  double from[2] = {0, 0}, to[2] = {0, 0};  // pixels of that camera's own image
  double thickness = 0.02;                  // scene units
  double time_scale = 1.0;                  // scene units per second
};

enum class ViewMode { kPlain, kSelection, kMask, kDepth, kIds };
bool view_mode_named(const std::string& name, ViewMode* out);
// The colour the object-id view gives a label (8-bit sRGB; black: nothing drawn).
void label_colour(uint32_t label, uint8_t rgb[3]);

// The render.splat step (TOML text, one [[step]] table) that renders `view`, writing
// `output`: the page's views, written into the job so strokes can name them.
std::string view_step_toml(const ViewSpec& view, const std::string& output);

class Preview {
 public:
  // cache_bytes: the store's tile cache; slice_bytes: the most the kept slice may hold.
  static Status open(const std::string& store_path, size_t cache_bytes, size_t slice_bytes,
                     std::unique_ptr<Preview>* out);
  // After a write by someone else (an Apply, an undo): reads the latest version.
  Status reopen();

  // frame: a store frame; selection: the named selection the overlay and mask show.
  // draft_samples > 0: a draft while the camera moves, from at most about that many of the
  // frame's samples (every k-th, their splats sqrt(k) times wider), not what hv run writes.
  Status render_png(const ViewSpec& view, int frame, ViewMode mode, const std::string& selection,
                    std::string* png, double* seconds = nullptr, size_t draft_samples = 0);
  // What an edit step (edit.delete, edit.transform, edit.clone: `step_toml`, one [[step]])
  // would show in `view` at `frame`, before it is applied: the frame's samples with the
  // selection's removed (delete, transform) and its samples mapped into this frame added
  // (transform, clone), mapped by the edit's own map and animation (keyframes, follow) from
  // every frame that lands here: a map that mixes space into time gathers several. One
  // that gathers more than 64 frames, or sends all time to one instant, is refused (Apply
  // shows it).
  Status render_edit_preview_png(const ViewSpec& view, int frame, const std::string& step_toml,
                                 std::string* png, double* seconds = nullptr);
  // The space-time slice of `line`, width x height, in `mode`.
  Status render_line_slice_png(const LineSliceSpec& line, int width, int height, ViewMode mode,
                               const std::string& selection, std::string* png,
                               double* seconds = nullptr);

  // The centre (mean position, scene units) of `selection`'s samples at `frame`, and how
  // many there are: where the page's transform handles sit and what they turn about.
  // InvalidArgument naming the selection or the frame when it has none there.
  Status selection_centre(const std::string& selection, int frame, double centre[3],
                          uint64_t* samples);

  // Calls `fn` with the store, its capture rig (null: none) and its bounds, while no
  // reopen() can swap them (a state request during an Apply).
  void read(const std::function<void(const Store&, const Capture*, const Bounds4&)>& fn) const;
  // The rig: stable between reopen()s, which only the writer (an Apply, undo) calls.
  const Capture* capture() const { return has_capture_ ? &capture_ : nullptr; }
  uint64_t version() const;

 private:
  Preview() = default;
  Status load_slice(int frame, const JobStep& slice_step, const std::string& key);
  Status load_time_slice(int frame);
  Status check_steps(const Job& job) const;
  Status source_frames(const Affine4& map, int frame, const Store& from, const Bounds4& from_bounds,
                       int* first, int* last) const;
  // The job text's two steps (a slice, a render), checked as a job's are, rendered;
  // `replace`, if given, instead of the slice's samples, and `more_objects` after the
  // store's objects (those an edit's Apply would add for its moved samples).
  Status render_steps(const std::string& text, int frame, ViewMode mode,
                      const std::string& selection, std::string* png, double* seconds,
                      size_t draft_samples = 0, const std::vector<SliceSample>* replace = nullptr,
                      const std::vector<Eigen::Matrix4d>* more_objects = nullptr);

  std::string path_;
  size_t cache_bytes_ = 0, slice_bytes_ = 0;
  std::unique_ptr<Store> store_;
  Capture capture_;
  bool has_capture_ = false;
  Bounds4 bounds_;         // of the version opened (StoreSummary's, read once a reopen)
  mutable std::mutex mu_;  // one render at a time (the cache and the kept slice)
  int slice_frame_ = -1;
  std::string slice_key_;  // the slice step the kept samples are of
  uint64_t slice_version_ = 0;
  std::vector<SliceSample> samples_;
  std::unique_ptr<UnitScratch> scratch_;  // the splatter's buffers, kept between views
};

}  // namespace hv
