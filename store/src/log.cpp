// set_log_level: hv's stderr logger (store/log.h).
#include "store/log.h"

#include <spdlog/sinks/stdout_sinks.h>

namespace hv {
namespace {

// Library users (tests, benchmarks, fuzzers) get hv's default level, warn, too: spdlog's
// own default would print every info line.
const bool kDefaultLevel = [] {
  spdlog::set_level(spdlog::level::warn);
  return true;
}();

}  // namespace

Status set_log_level(const std::string& level) {
  const spdlog::level::level_enum l = spdlog::level::from_str(level);
  // from_str maps every unknown name to "off"; only the four documented names are taken.
  if (level != "error" && level != "warn" && level != "info" && level != "debug") {
    return Status::invalid_argument("--log-level '" + level + "' (one of error, warn, info, debug)");
  }
  static const bool installed = [] {
    auto logger = spdlog::stderr_logger_mt("hv");
    logger->set_pattern("hv %l: %v");
    spdlog::set_default_logger(logger);
    return true;
  }();
  (void)installed;
  spdlog::set_level(l);
  return Status::ok();
}

}  // namespace hv
