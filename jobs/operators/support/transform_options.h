#pragma once
// The 4D transform options shared by the edit operators (edit.transform, edit.clone,
// edit.paste), internal to jobs/: scale, rotation and a space-time rotation about a
// pivot, a time scale about a pivot frame, then a translation and a time shift; or a
// whole [A | b] matrix.

#include <vector>

#include "jobs/job.h"
#include "ops/edit.h"
#include "store/store.h"

namespace hv {

void add_transform_options(std::vector<OptionSpec>* options);
Status check_transform_options(const JobStep& step);
// The map of a step's options, for a store of this frame rate.
Affine4 transform_of(const JobStep& step, double fps);

// The animation of a step's keyframes and follow options (content trajectory scripting,
// Sect. 7), or an empty function when it has none. `store` holds the selections that
// `follow` and the step's own `selection` name.
Status animation_of(const JobStep& step, const Store& store, const Affine4& base,
                    std::function<Affine4(int64_t frame)>* out);

}  // namespace hv
