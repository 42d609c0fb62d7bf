// edit.transform and edit.clone: a 4D affine map of a named selection (paper Sect. 5),
// moving it, or adding a mapped copy with new ids.
#include "jobs/operators/edit_ops.h"
#include "jobs/operators/support/transform_options.h"

namespace hv {
namespace {

class TransformOp final : public Operator {
 public:
  explicit TransformOp(bool clone) : clone_(clone) {
    using T = OptionType;
    spec_.name = clone ? "edit.clone" : "edit.transform";
    spec_.help =
        clone
            ? "Clone a named selection (copy and paste in one step, Sect. 5): mapped copies with "
              "new ids "
              "join select_as; the originals stay. One store transaction."
            : "Move a named selection by a 4D affine map (Sect. 5): translate, rotate, scale or "
              "mirror about "
              "a pivot, shift or scale time, rotate a space axis into time. Tangents and the Eq. 3 "
              "covariance follow (V' = A V A^T); ids stay. One store transaction.";
    spec_.options = {{"selection", T::kString, "", "the selection to map", true}};
    if (clone)
      spec_.options.push_back(
          {"select_as", T::kString, "", "the copies form (or join) this selection"});
    add_transform_options(&spec_.options);
  }
  OperatorPhase phase() const override { return OperatorPhase::kStoreWrite; }
  Status check_step(const JobStep& s) const override { return check_transform_options(s); }
  Status check_inputs(const JobStep& s, CheckContext* ctx) const override {
    HV_RETURN_IF_ERROR(need_selection(s, "selection", *ctx));
    HV_RETURN_IF_ERROR(need_selection(s, "follow", *ctx));
    if (clone_) HV_RETURN_IF_ERROR(add_new_selection(s, "select_as", true, ctx));
    return Status::ok();
  }
  Status write_store(const JobStep& s, const WriteContext& ctx, StepReport* report) const override {
    EditOptions o;
    o.map = transform_of(s, ctx.store->options().grid.fps);
    HV_RETURN_IF_ERROR(animation_of(s, *ctx.store, o.map, &o.animate));
    o.buffer_bytes = ctx.mem_bytes / 4;
    if (clone_) o.select_as = s.text("select_as");
    o.on_tiles = tile_progress(ctx, clone_ ? "cloning" : "moving");
    EditStats st;
    Status r = edit_selection(ctx.store, s.text("selection"),
                              clone_ ? EditAction::kClone : EditAction::kTransform, o, &st);
    if (!r.is_ok()) return step_status(s, "selection", r);
    report_edit(st, report);
    return Status::ok();
  }

 private:
  bool clone_;
};

}  // namespace

const Operator* edit_transform_operator() {
  static const TransformOp op(false);
  return &op;
}

const Operator* edit_clone_operator() {
  static const TransformOp op(true);
  return &op;
}

}  // namespace hv
