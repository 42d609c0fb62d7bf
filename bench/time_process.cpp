// hv_time_process RUNS PROGRAM [ARGS...]: runs PROGRAM RUNS times (its stdout and stderr
// to /dev/null) and prints "median_ms min_ms max_rss_kib" of the runs. A separate, tiny
// program because a child's peak RSS counts from its parent's: timed from inside
// hv_bench (44 MiB), even /bin/true would read 44 MiB (bench/startup.h).
#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

extern char** environ;

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: hv_time_process RUNS PROGRAM [ARGS...]\n");
    return 2;
  }
  const int runs = std::max(1, std::atoi(argv[1]));
  std::vector<double> ms;
  long max_rss = 0;
  for (int r = 0; r < runs; ++r) {
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
    const auto t0 = std::chrono::steady_clock::now();
    pid_t pid = 0;
    const int rc = posix_spawn(&pid, argv[2], &fa, nullptr, argv + 2, environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) {
      std::fprintf(stderr, "hv_time_process: cannot spawn %s\n", argv[2]);
      return 1;
    }
    int status = 0;
    rusage use{};
    wait4(pid, &status, 0, &use);
    ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      std::fprintf(stderr, "hv_time_process: %s exited with status %d\n", argv[2], status);
      return 1;
    }
    max_rss = std::max(max_rss, use.ru_maxrss);  // KiB on Linux
  }
  std::sort(ms.begin(), ms.end());
  std::printf("%.3f %.3f %ld\n", ms[ms.size() / 2], ms.front(), max_rss);
  return 0;
}
