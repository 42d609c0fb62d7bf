// The closed list of job operators, and what jobs/job.h derives from it.
#include "jobs/operators/operators.h"

#include <cmath>

namespace hv {

// The closed list of operators, one line each (its factory, defined in its file), in the
// order `hv ops` lists them.
#define HV_OPERATORS(X)                                 \
  X(slice_operator)           /* ops.slice */           \
  X(select_operator)          /* ops.select */          \
  X(graphcut_operator)        /* ops.select.graphcut */ \
  X(select_rename_operator)   /* ops.select.rename */   \
  X(splat_operator)           /* render.splat */        \
  X(export_points_operator)   /* export.points */       \
  X(edit_delete_operator)     /* edit.delete */         \
  X(edit_transform_operator)  /* edit.transform */      \
  X(edit_clone_operator)      /* edit.clone */          \
  X(edit_copy_operator)       /* edit.copy */           \
  X(edit_cut_operator)        /* edit.cut */            \
  X(edit_paste_operator)      /* edit.paste */          \
  X(composite_image_operator) /* composite.image */     \
  X(composite_video_operator) /* composite.video */     \
  X(composite_mesh_operator)  /* composite.mesh */

#define HV_DECLARE_OPERATOR(factory) const Operator* factory();
HV_OPERATORS(HV_DECLARE_OPERATOR)
#undef HV_DECLARE_OPERATOR

const std::vector<const Operator*>& operators() {
#define HV_LIST_OPERATOR(factory) factory(),
  static const std::vector<const Operator*> all = {HV_OPERATORS(HV_LIST_OPERATOR)};
#undef HV_LIST_OPERATOR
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
    case OptionType::kBool:
      return "bool";
    case OptionType::kInt:
      return "int";
    case OptionType::kDouble:
      return "number";
    case OptionType::kString:
      return "string";
    case OptionType::kVector:
      return "array";
    case OptionType::kKeyframes:
      return "keyframes";
    case OptionType::kStrokes:
      return "strokes";
  }
  return "?";
}

Status step_error(const JobStep& step, const std::string& option, const std::string& message) {
  return Status::invalid_argument(step.where(option) + ": " + message);
}

Status step_status(const JobStep& step, const std::string& option, const Status& s) {
  if (s.is_ok()) return s;
  if (s.is_invalid_argument() || s.is_not_found()) return s.with_context(step.where(option));
  return s.with_context(step.loc.to_string() + ": step " + std::to_string(step.index + 1) + " (" +
                        step.op + ")");
}

Status need_capture_camera(const JobStep& step, const std::string& option, const Capture* capture) {
  const std::string& name = step.text(option);
  if (!capture) {
    return Status::invalid_argument(
        step.where(option) + ": camera '" + name +
        "' is a capture camera, so the job needs job.capture = \"capture.toml\"");
  }
  if (!capture->camera(name)) {
    return Status::invalid_argument(step.where(option) + ": no camera '" + name + "' in " +
                                    capture->path + " (it has " + capture->camera_names() + ")");
  }
  return Status::ok();
}

Status need_selection(const JobStep& step, const std::string& option, const CheckContext& ctx) {
  const std::string& name = step.text(option);
  if (name.empty() || ctx.selections.count(name)) return Status::ok();
  return step_error(step, option,
                    "no selection '" + name + "' in the store or made by an earlier step");
}

Status add_new_selection(const JobStep& step, const std::string& option, bool optional,
                         CheckContext* ctx) {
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
      return step_error(step, option,
                        "frame " + std::to_string(static_cast<long long>(fr[i])) +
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
