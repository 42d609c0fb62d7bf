#pragma once
// The start-up workload of hv_bench: how long a process of the hv binary takes and how
// much memory it maps for commands that do almost nothing, beside the cheapest possible
// process (/bin/true) in the same run (issue 12; docs/PERFORMANCE.md, "Start-up").
#include <string>
#include <vector>

namespace hv::bench {

struct StartupFigure {
  std::string command;   // as run, e.g. "hv --version"
  double median_ms = 0;  // wall time of spawn to exit, median of the runs
  double min_ms = 0;
  double max_rss_mib = 0;  // the child's peak resident set, largest over the runs
};

// Runs each argv `runs` times through hv_time_process (stdout and stderr to /dev/null);
// argv[0] is the program's path. False (with *error naming the command) if one cannot be
// spawned or exits non-zero.
bool time_processes(const std::vector<std::vector<std::string>>& commands, int runs,
                    std::vector<StartupFigure>* out, std::string* error);

}  // namespace hv::bench
