#pragma once
// What the edit operators (jobs/operators/edit_*_op.cpp) share, internal to jobs/.

#include <cstdint>
#include <functional>
#include <string>

#include "jobs/operators/operators.h"
#include "ops/edit.h"

namespace hv {

// The folder of a named clipboard kept with the store: STORE/clipboard/NAME (a store).
std::string clipboard_path(const std::string& store, const std::string& name);

// A clipboard name is a plain file name: letters, digits, '-', '_', '.'.
Status check_clipboard_name(const JobStep& step, const std::string& option);

// Fills a step report from edit statistics.
void report_edit(const EditStats& st, StepReport* report);

// The step's progress hook as an edit's tile callback, reporting `phase` ("moving",
// "copying", ...); empty when nobody listens.
std::function<void(uint64_t, uint64_t)> tile_progress(const WriteContext& ctx, const std::string& phase);

}  // namespace hv
