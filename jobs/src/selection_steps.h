#pragma once
// The job steps that change a named selection (ops.select, ops.select.graphcut), internal
// to jobs/. Each opens the store as its writer, writes the whole change in one store
// transaction (a failed or killed step leaves the selection as it was) and closes it.
//
// Screen-space input (marquee and lasso corners, brush and stroke points) is in pixels of
// a capture camera; brush points become spheres on the front surface of a z-buffer.

#include <string>
#include <vector>

#include "ingest/capture.h"
#include "jobs/job.h"
#include "ops/ops.h"

namespace hv {

struct SelectionContext {
  std::string store;       // path
  size_t cache_bytes = 0;  // the store's tile cache
  size_t mem_bytes = 0;    // the job's whole budget (--mem)
  const Capture* capture = nullptr;
  int first = 0, last = 0;  // the job's frames
};

struct SelectionStepResult {
  SelectStats select;
  GraphCutStats cut;  // ops.select.graphcut only
};

// InvalidArgument naming the step's option unless it names a camera of `capture` (null:
// the job has no job.capture).
Status need_capture_camera(const JobStep& step, const std::string& option, const Capture* capture);

// Checks a step's screen points against its camera's image, before anything runs.
Status validate_selection_step(const JobStep& step, const Capture* capture);

Status run_select_step(const SelectionContext& ctx, const JobStep& step, SelectionStepResult* out);
Status run_graphcut_step(const SelectionContext& ctx, const JobStep& step, SelectionStepResult* out);

}  // namespace hv
