// ops.select.rename: a named selection under a new name (its samples and bit unchanged).
#include "jobs/operators/operators.h"

namespace hv {
namespace {

class RenameOp final : public Operator {
 public:
  RenameOp() {
    using T = OptionType;
    spec_ = {"ops.select.rename",
             "Rename a named selection (its samples unchanged). One store transaction.",
             {
                 {"selection", T::kString, "", "the selection to rename", true},
                 {"to", T::kString, "", "its new name", true},
             }};
  }
  OperatorPhase phase() const override { return OperatorPhase::kStoreWrite; }

  Status check_inputs(const JobStep& s, CheckContext* ctx) const override {
    HV_RETURN_IF_ERROR(need_selection(s, "selection", *ctx));
    const Status name = check_selection_name(s.text("to"));
    if (!name.is_ok()) return step_error(s, "to", name.message());
    if (ctx->selections.count(s.text("to")))
      return step_error(s, "to", "there is a selection '" + s.text("to") + "' already");
    ctx->selections.erase(s.text("selection"));
    ctx->selections.insert(s.text("to"));
    return Status::ok();
  }

  Status write_store(const JobStep& s, const WriteContext& ctx, StepReport*) const override {
    const Status r = rename_selection(ctx.store, s.text("selection"), s.text("to"));
    return r.is_ok() ? r : step_status(s, "selection", r);
  }
};

}  // namespace

const Operator* select_rename_operator() {
  static const RenameOp op;
  return &op;
}

}  // namespace hv
