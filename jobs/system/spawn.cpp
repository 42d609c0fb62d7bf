// run_program: posix_spawnp with an argument vector (jobs/system/spawn.h).
#include "jobs/system/spawn.h"

#include <errno.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

extern char** environ;

namespace hv {

namespace {

// Spawns argv with stdout captured into *out (nullptr: to /dev/null) and waits; see run_program.
int spawn_and_wait(const std::vector<std::string>& argv, bool quiet, std::string* out) {
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  int pipe_fd[2] = {-1, -1};
  if (out && pipe(pipe_fd) != 0) return 127;
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  if (out) {
    posix_spawn_file_actions_adddup2(&fa, pipe_fd[1], STDOUT_FILENO);
    posix_spawn_file_actions_addclose(&fa, pipe_fd[0]);
    posix_spawn_file_actions_addclose(&fa, pipe_fd[1]);
  } else {
    posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  }
  if (quiet) posix_spawn_file_actions_addopen(&fa, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  const int err = posix_spawnp(&pid, args[0], &fa, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (out) {
    close(pipe_fd[1]);
    if (err == 0) {
      char buf[4096];
      ssize_t n;
      while ((n = read(pipe_fd[0], buf, sizeof(buf))) != 0) {
        if (n > 0)
          out->append(buf, static_cast<size_t>(n));
        else if (errno != EINTR)
          break;
      }
    }
    close(pipe_fd[0]);
  }
  if (err != 0) return 127;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
  }
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 127;
}

}  // namespace

int run_program(const std::vector<std::string>& argv, bool quiet) {
  return spawn_and_wait(argv, quiet, nullptr);
}

int run_program_capture(const std::vector<std::string>& argv, std::string* out) {
  out->clear();
  return spawn_and_wait(argv, false, out);
}

}  // namespace hv
