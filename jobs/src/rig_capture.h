#pragma once
// The capture a job without job.capture sees, internal to jobs/: the cameras the store
// recorded at ingest (its rig), at the store's rate and units.

#include <string>

#include "ingest/capture.h"
#include "store/store.h"

namespace hv {

// False when the store recorded no rig (then there is no capture).
bool capture_from_rig(const Store& store, const std::string& store_path, Capture* out);

}  // namespace hv
