#pragma once
// What the compositing operators (jobs/operators/composite_*_op.cpp) share, internal to
// jobs/: the options every inserted medium has (frames, spacing, label, select_as and
// the transform options), their checks, and reading them into ops/ options.

#include <vector>

#include "jobs/operators/operators.h"
#include "ops/media.h"

namespace hv {

// Appends frames, spacing, label, select_as and the transform options.
void add_media_options(std::vector<OptionSpec>* options);
// Checks them (follow is refused: insert with select_as, then transform with follow).
Status check_media_options(const JobStep& step);
// The frame range, spacing and label, and the map, animation and selection, for `ctx`'s store.
Status read_media_options(const JobStep& step, const WriteContext& ctx, MediaQuadOptions* media,
                          EditOptions* edit);

}  // namespace hv
