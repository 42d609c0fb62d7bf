// The store's rig as a capture (jobs/src/rig_capture.h).
#include "jobs/src/rig_capture.h"

namespace hv {

bool capture_from_rig(const Store& store, const std::string& store_path, Capture* out) {
  if (store.rig().empty()) return false;
  *out = Capture();
  out->path = store_path + " (its capture rig)";
  out->fps = store.options().grid.fps;
  out->units_per_metre = store.options().units_per_metre;
  for (const Camera& c : store.rig()) {
    CaptureCamera cc;
    cc.camera = c;
    out->cameras.push_back(cc);
  }
  return true;
}

}  // namespace hv
