#pragma once
// What the edit operators (jobs/operators/edit_*_op.cpp) share, internal to jobs/.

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

}  // namespace hv
