// Timing processes through hv_time_process (bench/startup.h).
#include "bench/startup.h"

#include <cstdio>

namespace hv::bench {
namespace {

std::string quoted(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

}  // namespace

bool time_processes(const std::vector<std::vector<std::string>>& commands, int runs,
                    std::vector<StartupFigure>* out, std::string* error) {
  for (const std::vector<std::string>& argv : commands) {
    StartupFigure fig;
    std::string line = quoted(HV_BENCH_TIME_PROCESS) + " " + std::to_string(runs);
    for (const std::string& a : argv) {
      fig.command += (fig.command.empty() ? "" : " ") + a;
      line += " " + quoted(a);
    }
    FILE* p = ::popen(line.c_str(), "r");
    long rss_kib = 0;
    const bool read =
        p && std::fscanf(p, "%lf %lf %ld", &fig.median_ms, &fig.min_ms, &rss_kib) == 3;
    const int status = p ? ::pclose(p) : -1;
    if (!read || status != 0) {
      *error = fig.command + ": did not run to a clean exit";
      return false;
    }
    fig.max_rss_mib = rss_kib / 1024.0;
    out->push_back(fig);
  }
  return true;
}

}  // namespace hv::bench
