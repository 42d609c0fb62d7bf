#pragma once
// Progress: a one-line progress bar on a terminal, plain periodic lines otherwise
// (logs, CI), each with the elapsed time and an estimate of the time left (from the
// rate so far). Writes to stderr. Not thread-safe: call from one thread (the writer stage).

#include <chrono>
#include <string>

namespace hv {

class Progress {
 public:
  Progress(std::string label, bool quiet);
  // Reports `done` of `total` units; `detail` is appended (e.g. throughput).
  void update(long done, long total, const std::string& detail);
  void finish(const std::string& detail);
  // Ends a terminal bar's line where the work stopped short, so what is printed next (an
  // error) starts a line of its own. Nothing in plain mode, or when no bar was drawn.
  void interrupt();

 private:
  std::string label_;
  bool quiet_;
  bool tty_;
  std::chrono::steady_clock::time_point start_, last_;
  int last_percent_ = -1;
  bool drawn_ = false;  // a terminal bar's line is open
};

}  // namespace hv
