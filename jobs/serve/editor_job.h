#pragma once
// The job hv serve builds: every action of the page is a step of an ordinary job file
// (docs/serve.md). Steps are kept as JSON objects {op, options, comment}; a stroke's view
// may be given as the camera the page showed (a capture camera at its size, or
// matrices), and becomes a render.splat step of the job that the stroke names by number
// (`view = N`), so the job replays with `hv run` and shows what was painted on.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "jobs/serve/preview.h"
#include "store/base/status.h"

namespace hv {

class EditorJob {
 public:
  // A new job over `store_path`, saved at `job_path`; its views render into
  // `views_dir` (a folder next to the job file).
  EditorJob(std::string store_path, std::string job_path, std::string views_dir);

  // The steps of an existing job file (one hv serve saved, or any other): they are taken
  // as already applied to the store.
  Status load(const std::string& job_path);

  // The page's steps, their stroke views turned into view steps of this job. `*toml` is a
  // job of the views and these steps alone (numbered for it), for the runner to apply;
  // nothing changes until commit() with the same steps.
  Status prepare(const nlohmann::json& steps, const Capture* capture, std::string* apply_toml,
                 nlohmann::json* resolved);
  // A render step of the page's render panel (render.splat or export.points): checked
  // like the others, its output put under the job file's folder (a relative path without
  // ".."; the job holds it resolved). `*toml` is a job of a time slice and this step.
  Status prepare_render(const nlohmann::json& step, std::string* run_toml,
                        nlohmann::json* resolved) const;
  void commit_render(const nlohmann::json& resolved) { renders_.push_back(resolved); }
  // Records prepared steps as applied, with the store versions before and after.
  void commit(const nlohmann::json& resolved, uint64_t version_before, uint64_t version_after);

  // Undo / redo: the last applied action, and the version to go back (or forward) to.
  bool can_undo() const { return !actions_.empty() && actions_.back().version_before > 0; }
  bool can_redo() const { return !redo_.empty(); }
  uint64_t undo_target() const { return actions_.back().version_before; }
  uint64_t redo_target() const { return redo_.back().version_after; }
  void undone();
  void redone();

  // The whole job as TOML (what save() writes): [vars] store, [job], every step with its
  // comment.
  std::string toml() const;
  Status save(Env* env) const;
  const std::string& path() const { return job_path_; }
  nlohmann::json steps_json() const;

 private:
  struct Action {
    std::vector<nlohmann::json> steps;  // the store-writing steps of one Apply
    std::vector<nlohmann::json> views;  // the view steps it added
    uint64_t version_before = 0, version_after = 0;
  };
  // The 1-based step number of `view` in the whole job, adding its step if new.
  int view_number(const ViewSpec& view, std::vector<nlohmann::json>* added) const;
  std::vector<nlohmann::json> all_steps() const;

  std::string store_path_, job_path_, views_dir_;
  std::vector<nlohmann::json> loaded_;  // steps of the job file opened with --job
  std::vector<Action> actions_, redo_;
  std::vector<nlohmann::json> renders_;  // the render panel's steps, in the order run
};

// A view as the page sends it ({camera} with an optional width and height, or K,
// world_to_camera, width and height), checked strictly: unknown keys, wrong types, sizes.
Status view_from_json(const nlohmann::json& v, ViewSpec* out);

// One step (JSON {op, options, comment}) as a TOML [[step]] table; `options` values are
// JSON scalars, arrays and objects (inline tables).
std::string step_toml(const nlohmann::json& step);

}  // namespace hv
