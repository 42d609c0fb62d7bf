#pragma once
// hv's diagnostic log (spdlog): one line per event on stderr, "hv LEVEL: message".
// Commands log at warn by default; `hv --log-level info|debug` shows what each stage
// did (steps, commits, cuts; units and segments at debug). Progress lines and errors
// are not log lines: they are printed whatever the level.
#include <spdlog/spdlog.h>

#include <string>
#include <vector>

#include "store/base/status.h"

namespace hv {

// The levels `--log-level` takes, quietest first.
const std::vector<std::string>& log_levels();

// Sets up the stderr logger at `level` (one of log_levels()); InvalidArgument for
// another name.
Status set_log_level(const std::string& level);

}  // namespace hv
