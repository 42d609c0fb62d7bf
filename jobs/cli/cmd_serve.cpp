// hv serve: the interactive editor as a local web page (jobs/serve/server.h, docs/serve.md).
#include <malloc.h>
#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <thread>

#include "jobs/cli/commands.h"
#include "jobs/serve/server.h"
#include "jobs/system/resources.h"
#include "store/base/log.h"

namespace hv::cli {
namespace {

struct ServeArgs {
  std::string store, job, bind = "127.0.0.1", mem = "1G";
  std::vector<std::string> allow_hosts;
  int port = 0;
};

int run_serve(const ServeArgs& a) {
  // Requests run on the HTTP library's pool of threads, and glibc gives each thread that
  // allocates its own arena, which keeps what a view freed for that thread alone: a
  // session of 49 views, a cut and a render under --mem 256M peaked at 342 MiB (28 MiB of them
  // fixed) with the default arenas, 198 MiB with two (tests/jobs/serve_test.cpp, ServeMemory).
  mallopt(M_ARENA_MAX, 2);
  ServeOptions o;
  o.store = a.store;
  Status s = parse_bytes(a.mem, &o.mem_bytes);
  if (!s.is_ok()) return report_error("serve", s.with_context("--mem"));
  o.bind = a.bind;
  o.allow_hosts = a.allow_hosts;
  o.port = a.port;
  namespace fs = std::filesystem;
  if (!a.job.empty()) {
    o.job = a.job;
    o.job_exists = fs::exists(a.job);
  } else {  // a new job next to the store: STORE-edit.toml, -2, -3 ... if taken
    const fs::path store = fs::absolute(a.store).lexically_normal();
    const fs::path base = (store.has_filename() ? store : store.parent_path());
    for (int i = 1; i < 1000 && o.job.empty(); ++i) {
      const fs::path p = base.parent_path() / (base.filename().string() + "-edit" +
                                               (i > 1 ? "-" + std::to_string(i) : "") + ".toml");
      if (!fs::exists(p)) o.job = p.string();
    }
  }
  std::unique_ptr<EditorServer> server;
  s = EditorServer::create(o, &server);
  if (!s.is_ok()) return report_error("serve", s);
  int port = 0;
  s = server->bind(&port);
  if (!s.is_ok()) return report_error("serve", s);
  if (a.bind != "127.0.0.1" && a.bind != "localhost" && a.bind != "::1") {
    std::fprintf(
        stderr,
        "hv serve: warning: listening on %s, not only this machine: anyone who can reach it "
        "and has the URL's token can edit the store\n",
        a.bind.c_str());
  }
  std::printf("hv serve: %s\n  store: %s\n  job:   %s (%s; Save writes it)\n  Ctrl+C stops\n",
              server->url().c_str(), o.store.c_str(), o.job.c_str(),
              o.job_exists ? "its steps are opened" : "new");
  std::fflush(stdout);
  // Ctrl+C and SIGTERM are taken by one thread that waits for them (blocked in every
  // other, which inherit the mask), so stopping runs as ordinary code, not in a handler.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);
  std::atomic<bool> stopped_itself{false};
  std::thread waiter([&] {
    int sig = 0;
    sigwait(&stop_signals, &sig);
    if (!stopped_itself) server->stop();
  });
  server->run();
  stopped_itself = true;
  kill(getpid(), SIGTERM);  // wakes the waiter if the server stopped on its own
  waiter.join();
  return 0;
}

}  // namespace

void add_serve(CLI::App& app, int* rc) {
  auto a = std::make_shared<ServeArgs>();
  auto* cmd = app.add_subcommand(
      "serve",
      "The interactive editor as a local web page: look, paint strokes, cut, edit, "
      "undo; every action is a step of a job file that hv run replays");
  cmd->add_option("STORE", a->store, "Store folder")->required();
  cmd->add_option("--job", a->job,
                  "The job file the page saves into; an existing one's steps are opened "
                  "(default: a new STORE-edit.toml next to the store)");
  cmd->add_option("--port", a->port, "Port (0: a free one)")
      ->capture_default_str()
      ->check(CLI::Range(0, 65535));
  cmd->add_option("--bind", a->bind,
                  "Address to listen on (anything but 127.0.0.1 prints a warning)")
      ->capture_default_str();
  cmd->add_option(
      "--allow-host", a->allow_hosts,
      "Another name the page is opened by (its Host header), e.g. this machine's name with "
      "--bind 0.0.0.0 (which allows its host name itself); repeatable");
  cmd->add_option("--mem", a->mem,
                  "Memory budget: the views' tile cache and frame, and each Apply as hv run --mem")
      ->capture_default_str();
  cmd->callback([=] { *rc = run_serve(*a); });
}

}  // namespace hv::cli
