// edit.delete: remove a named selection's samples (paper Sect. 5).
#include "jobs/operators/edit_ops.h"

namespace hv {
namespace {

class DeleteOp final : public Operator {
 public:
  DeleteOp() {
    spec_ = {"edit.delete",
             "Delete the samples of a named selection (Sect. 5). One store transaction: a failed "
             "or killed step "
             "leaves the store as it was; the version it makes is listed by hv log.",
             {{"selection", OptionType::kString, "", "the selection to delete", true}}};
  }
  OperatorPhase phase() const override { return OperatorPhase::kStoreWrite; }
  Status check_inputs(const JobStep& s, CheckContext* ctx) const override {
    return need_selection(s, "selection", *ctx);
  }
  Status write_store(const JobStep& s, const WriteContext& ctx, StepReport* report) const override {
    EditOptions o;
    o.buffer_bytes = ctx.mem_bytes / 4;
    o.on_tiles = tile_progress(ctx, "deleting");
    EditStats st;
    Status r = edit_selection(ctx.store, s.text("selection"), EditAction::kDelete, o, &st);
    if (!r.is_ok()) return step_status(s, "selection", r);
    report_edit(st, report);
    return Status::ok();
  }
};

}  // namespace

const Operator* edit_delete_operator() {
  static const DeleteOp op;
  return &op;
}

}  // namespace hv
