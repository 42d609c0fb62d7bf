// The closed list of job operators, and what jobs/job.h derives from it.
#include "jobs/operators/operators.h"

#include <cmath>

namespace hv {

const std::vector<const Operator*>& operators() {
  static const std::vector<const Operator*> all = {
      slice_operator(),         select_operator(),         graphcut_operator(),   select_rename_operator(),
      splat_operator(),
      export_points_operator(), edit_delete_operator(),    edit_transform_operator(), edit_clone_operator(),
      edit_copy_operator(),     edit_cut_operator(),       edit_paste_operator(),     composite_image_operator(),
      composite_video_operator(), composite_mesh_operator(),
  };
  return all;
}

const Operator* find_operator_impl(const std::string& name) {
  for (const Operator* op : operators()) {
    if (op->spec().name == name) return op;
  }
  return nullptr;
}

const std::vector<OperatorSpec>& operator_registry() {
  static const std::vector<OperatorSpec> specs = [] {
    std::vector<OperatorSpec> v;
    for (const Operator* op : operators()) v.push_back(op->spec());
    return v;
  }();
  return specs;
}

bool operator_writes_store(const std::string& name) {
  const Operator* op = find_operator_impl(name);
  return op && op->phase() == OperatorPhase::kStoreWrite;
}

const OperatorSpec* find_operator(const std::string& name) {
  const Operator* op = find_operator_impl(name);
  return op ? &op->spec() : nullptr;
}

std::string option_type_name(OptionType t) {
  switch (t) {
    case OptionType::kBool: return "bool";
    case OptionType::kInt: return "int";
    case OptionType::kDouble: return "number";
    case OptionType::kString: return "string";
    case OptionType::kVector: return "array";
    case OptionType::kKeyframes: return "keyframes";
    case OptionType::kStrokes: return "strokes";
  }
  return "?";
}

Status step_error(const JobStep& step, const std::string& option, const std::string& message) {
  return Status::invalid_argument(step.where(option) + ": " + message);
}

Status step_status(const JobStep& step, const std::string& option, const Status& s) {
  if (s.is_ok()) return s;
  if (s.is_invalid_argument() || s.is_not_found()) return s.with_context(step.where(option));
  return s.with_context(step.loc.to_string() + ": step " + std::to_string(step.index + 1) + " (" + step.op + ")");
}

Status need_capture_camera(const JobStep& step, const std::string& option, const Capture* capture) {
  const std::string& name = step.text(option);
  if (!capture) {
    return Status::invalid_argument(step.where(option) + ": camera '" + name +
                                    "' is a capture camera, so the job needs job.capture = \"capture.toml\"");
  }
  if (!capture->camera(name)) {
    return Status::invalid_argument(step.where(option) + ": no camera '" + name + "' in " + capture->path +
                                    " (it has " + capture->camera_names() + ")");
  }
  return Status::ok();
}

Status need_selection(const JobStep& step, const std::string& option, const CheckContext& ctx) {
  const std::string& name = step.text(option);
  if (name.empty() || ctx.selections.count(name)) return Status::ok();
  return step_error(step, option, "no selection '" + name + "' in the store or made by an earlier step");
}

Status add_new_selection(const JobStep& step, const std::string& option, bool optional, CheckContext* ctx) {
  const std::string& name = step.text(option);
  if (optional && name.empty()) return Status::ok();
  const Status s = check_selection_name(name);
  if (!s.is_ok()) return step_error(step, option, s.message());
  ctx->selections.insert(name);
  return Status::ok();
}

Status check_step_frames(const JobStep& step, const std::string& option, const CheckContext& ctx) {
  const auto& fr = step.vec(option);
  for (size_t i = 0; i < fr.size() && i < 2; ++i) {
    if (fr[i] < 0) continue;  // -1: the job's
    if (fr[i] < ctx.first || fr[i] > ctx.last || fr[i] != std::floor(fr[i])) {
      return step_error(step, option, "frame " + std::to_string(static_cast<long long>(fr[i])) +
                                          " is not one of the job's frames " + std::to_string(ctx.first) + ".." +
                                          std::to_string(ctx.last));
    }
  }
  if (fr.size() == 2 && fr[0] >= 0 && fr[1] >= 0 && fr[1] < fr[0]) {
    return step_error(step, option, "the last frame is before the first");
  }
  return Status::ok();
}

TileProgress tile_progress(const WriteContext& ctx, const std::string& phase) {
  if (!ctx.progress) return nullptr;
  return [progress = ctx.progress, phase](uint64_t done, uint64_t total) {
    progress(phase, static_cast<long>(done), static_cast<long>(total), "tiles");
  };
}

}  // namespace hv
