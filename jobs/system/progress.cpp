#include "jobs/system/progress.h"

#include <unistd.h>

#include <cstdio>

namespace hv {

Progress::Progress(std::string label, bool quiet)
    : label_(std::move(label)),
      quiet_(quiet),
      tty_(::isatty(STDERR_FILENO) != 0),
      start_(std::chrono::steady_clock::now()),
      last_(start_) {}

namespace {

std::string duration_text(double s) {
  char b[32];
  if (s < 60) {
    std::snprintf(b, sizeof(b), "%.0f s", s);
  } else if (s < 3600) {
    std::snprintf(b, sizeof(b), "%d min %02d s", static_cast<int>(s / 60),
                  static_cast<int>(s) % 60);
  } else {
    std::snprintf(b, sizeof(b), "%d h %02d min", static_cast<int>(s / 3600),
                  static_cast<int>(s / 60) % 60);
  }
  return b;
}

// "12 s elapsed, ETA 30 s" (no ETA before the first unit or after the last).
std::string timing(double elapsed_s, long done, long total) {
  std::string t = duration_text(elapsed_s) + " elapsed";
  if (done > 0 && done < total) t += ", ETA " + duration_text(elapsed_s / done * (total - done));
  return t;
}

}  // namespace

void Progress::update(long done, long total, const std::string& detail) {
  if (quiet_ || total <= 0) return;
  const int percent = static_cast<int>(100 * done / total);
  const auto now = std::chrono::steady_clock::now();
  const std::string when = timing(std::chrono::duration<double>(now - start_).count(), done, total);
  if (tty_) {
    constexpr int kWidth = 30;
    const int fill = kWidth * percent / 100;
    std::fprintf(stderr, "\r%s [%.*s%*s] %3d%% %ld/%ld %s, %s\x1b[K", label_.c_str(), fill,
                 "##############################", kWidth - fill, "", percent, done, total,
                 detail.c_str(), when.c_str());
    std::fflush(stderr);
    drawn_ = true;
  } else if (done == total || percent / 10 != last_percent_ / 10 ||
             now - last_ > std::chrono::seconds(10)) {
    // Plain lines for logs: every 10 % or 10 s.
    std::fprintf(stderr, "%s: %ld/%ld (%d%%) %s, %s\n", label_.c_str(), done, total, percent,
                 detail.c_str(), when.c_str());
    last_ = now;
  }
  last_percent_ = percent;
}

void Progress::finish(const std::string& detail) {
  if (quiet_) return;
  if (tty_) std::fprintf(stderr, "\n");
  drawn_ = false;
  std::fprintf(stderr, "%s: done %s\n", label_.c_str(), detail.c_str());
}

void Progress::interrupt() {
  if (drawn_) std::fprintf(stderr, "\n");
  drawn_ = false;
}

}  // namespace hv
