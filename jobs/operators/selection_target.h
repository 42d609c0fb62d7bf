#pragma once
// What the steps that write a selection (ops.select, ops.select.graphcut) share, internal
// to jobs/: their first two options and how a step's mode is read.
#include <string>
#include <vector>

#include "jobs/job.h"
#include "ops/select.h"

namespace hv {

// `name`, the selection the step writes (required; `name_help` says how), then `mode`, how
// its region combines with what the selection holds: one of select_mode_names(), which the
// job parser checks with a did-you-mean.
std::vector<OptionSpec> selection_target_options(const std::string& name_help);

// The step's mode; the parser has checked it is one of the names.
SelectMode selection_mode(const JobStep& s);

}  // namespace hv
