// The compositing operators' shared options (jobs/operators/composite_ops.h).
#include "jobs/operators/composite_ops.h"

#include "jobs/operators/support/transform_options.h"

namespace hv {

void add_media_options(std::vector<OptionSpec>* options) {
  using T = OptionType;
  const std::vector<OptionSpec> media = {
      {"frames", T::kVector, "[-1, -1]",
       "first and last store frame it is shown on (-1: the store's)", false, 2},
      {"spacing", T::kDouble, "0.01", "sample spacing, metres (finer: sharper, more samples)"},
      {"label", T::kInt, "0",
       "the samples' label, the EXR id channel (0: 8388608 + the object id)"},
      {"select_as", T::kString, "", "the samples form (or join) this selection"},
  };
  options->insert(options->end(), media.begin(), media.end());
  add_transform_options(options);
}

Status check_media_options(const JobStep& s) {
  if (!(s.number("spacing") > 0)) return step_error(s, "spacing", "must be positive");
  if (s.integer("label") < 0 || s.integer("label") > 0xffffffffll)
    return step_error(s, "label", "must fit 32 bits");
  if (!s.text("follow").empty()) {
    return step_error(s, "follow",
                      "follow is for edit.transform and edit.clone: insert with select_as, then "
                      "transform that selection with follow");
  }
  return check_transform_options(s);
}

Status read_media_options(const JobStep& s, const WriteContext& ctx, MediaQuadOptions* mo,
                          EditOptions* o) {
  const Store& store = *ctx.store;
  mo->spacing_m = s.number("spacing");
  mo->label = static_cast<uint32_t>(s.integer("label"));
  const auto& fr = s.vec("frames");
  mo->first_frame = fr[0] >= 0 ? static_cast<int>(fr[0]) : *store.frames().begin();
  mo->last_frame = fr[1] >= 0 ? static_cast<int>(fr[1]) : *store.frames().rbegin();
  if (mo->last_frame < mo->first_frame)
    return step_error(s, "frames", "the last frame is before the first");
  o->map = transform_of(s, store.options().grid.fps);
  HV_RETURN_IF_ERROR(animation_of(s, store, o->map, &o->animate));
  o->select_as = s.text("select_as");
  o->buffer_bytes = ctx.mem_bytes / 4;
  return Status::ok();
}

}  // namespace hv
