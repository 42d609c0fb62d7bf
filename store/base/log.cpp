// set_log_level: hv's stderr logger (store/base/log.h).
#include "store/base/log.h"

#include <spdlog/sinks/stdout_sinks.h>

#include <algorithm>

namespace hv {
namespace {

// Library users (tests, benchmarks, fuzzers) get hv's default level, warn, too: spdlog's
// own default would print every info line.
const bool kDefaultLevel = [] {
  spdlog::set_level(spdlog::level::warn);
  return true;
}();

}  // namespace

const std::vector<std::string>& log_levels() {
  static const std::vector<std::string> levels = {"error", "warn", "info", "debug"};
  return levels;
}

Status set_log_level(const std::string& level) {
  // spdlog's from_str maps every unknown name to "off": only the documented names are taken.
  const auto& known = log_levels();
  if (std::find(known.begin(), known.end(), level) == known.end()) {
    return Status::invalid_argument("--log-level '" + level +
                                    "' (one of error, warn, info, debug)");
  }
  static const bool installed = [] {
    auto logger = spdlog::stderr_logger_mt("hv");
    logger->set_pattern("hv %l: %v");
    spdlog::set_default_logger(logger);
    return true;
  }();
  (void)installed;
  spdlog::set_level(spdlog::level::from_str(level));
  return Status::ok();
}

}  // namespace hv
