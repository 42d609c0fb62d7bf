#pragma once
// Plugins: the shared objects that hold hv's heaviest libraries (OpenImageIO, OpenVDB),
// dlopen()ed the first time a process needs them, so that commands that never touch an
// image or a VDB start without them (issue 12; docs/architecture.md, "Plugins").
//
// A plugin file is looked for, in order, in $HV_PLUGIN_DIR (when set, only there), beside
// the executable, in ../lib/hv/ from it, and in the build tree that built this hv.
// Thread-safety: safe to call from any thread; callers load each plugin once.
#include <string>

#include "store/base/status.h"

namespace hv {

// The address of the C function `entry` in plugin `file` (e.g. "hv_image_oiio.so"),
// loaded for the life of the process. Errors name the file and every place looked.
Status load_plugin_entry(const std::string& file, const std::string& entry, void** out);

}  // namespace hv
