#pragma once
// What the job operators (one file each in this folder) share. operators.cpp lists them
// all: the one closed list, so adding an operator is its file, one line there and its test.

#include <string>

#include "jobs/src/operator.h"
#include "ops/select.h"  // TileProgress
#include "render/image.h"

namespace hv {

// A render.splat step's image of a unit's samples and the camera it looked through: the
// pixels its run_unit writes to EXR/PNG, for a front end that shows them (hv serve).
Status render_splat_image(const JobStep& step, const UnitContext& ctx,
                          const std::vector<SliceSample>& samples, Image* image, Camera* camera);

// InvalidArgument naming the step's option unless it names a camera of `capture` (null:
// the job has no job.capture).
Status need_capture_camera(const JobStep& step, const std::string& option, const Capture* capture);

// InvalidArgument naming the step's option unless it is "" (every sample) or names a
// selection of the store or of an earlier step.
Status need_selection(const JobStep& step, const std::string& option, const CheckContext& ctx);

// A step that makes (or joins) the selection named by `option`: checks that it is a
// selection name (ops check_selection_name) and adds it to ctx->selections. `optional`:
// "" means none (select_as).
Status add_new_selection(const JobStep& step, const std::string& option, bool optional,
                         CheckContext* ctx);

// InvalidArgument naming the step's option unless its [first, last] frames (-1: the
// job's) lie within the job's frames.
Status check_step_frames(const JobStep& step, const std::string& option, const CheckContext& ctx);

// The step's progress hook as a tile callback of ops/ (tiles done of a total), reporting
// `phase` ("selecting", "moving", "copying", ...); empty when nobody listens.
TileProgress tile_progress(const WriteContext& ctx, const std::string& phase);

}  // namespace hv
