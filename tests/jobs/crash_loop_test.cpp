// Crash loops (docs/reliability.md): an ingest, a job of edit steps and a render job,
// each killed with SIGKILL at 50+ points spread over all of its file operations
// (FaultInjectionEnv::set_kill_at_op; an append is torn in half first). After each kill
// the store opens as a state an uninterrupted run passes through (before, or after a
// committed step; an ingest's checkpoints stay invisible until it commits), `check_store`
// finds no damage, and the resumed run ends bit-identical to the uninterrupted one,
// store and outputs.
//
// Every run is a forked child of a process that never starts a thread (TBB is not
// fork-safe once its workers run), and reports back through a pipe.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "ingest/ingest.h"
#include "ingest/synth/synth.h"
#include "jobs/job.h"
#include "jobs/runner.h"
#include "store/check.h"
#include "store/fault_injection_env.h"
#include "store/store.h"
#include "tests/support/fault_runs.h"
#include "tests/support/synth_store.h"
#include "tests/support/test_support.h"

namespace hv {
namespace {

namespace fs = std::filesystem;

struct ChildResult {
  bool killed = false;  // by SIGKILL
  int exit_code = -1;
  std::string text;  // what the child wrote to its pipe
};

// Runs body in a forked child; body's string is sent back, its status is the exit code.
ChildResult in_child(const std::function<Status(std::string*)>& body) {
  int fds[2];
  if (::pipe(fds) != 0) return {};
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(fds[0]);
    std::string text;
    const Status s = body(&text);
    if (!s.is_ok()) text = "error: " + s.to_string();
    for (size_t at = 0; at < text.size();) {
      const ssize_t n = ::write(fds[1], text.data() + at, text.size() - at);
      if (n <= 0) break;
      at += static_cast<size_t>(n);
    }
    ::_exit(s.is_ok() ? 0 : 1);
  }
  ::close(fds[1]);
  ChildResult r;
  char buf[4096];
  for (ssize_t n; (n = ::read(fds[0], buf, sizeof(buf))) > 0;)
    r.text.append(buf, static_cast<size_t>(n));
  ::close(fds[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  r.killed = WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// n kill points spread over [1, ops]: one drawn at random inside each of n equal parts.
std::vector<long> kill_points(long ops, int n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::set<long> at;
  for (int i = 0; i < n; ++i) {
    const long lo = 1 + ops * i / n, hi = std::max(lo, ops * (i + 1) / n);
    at.insert(std::uniform_int_distribution<long>(lo, hi)(rng));
  }
  return {at.begin(), at.end()};
}

// What a store looks like after a crash: "no store", or its digest if it opens clean.
Status observe(const std::string& store, std::string* out) {
  if (!Store::exists(Env::posix(), store) && !fs::exists(fs::path(store) / "CURRENT")) {
    *out = "no store";
    return Status::ok();
  }
  CheckReport rep;
  HV_RETURN_IF_ERROR(check_store(Env::posix(), store, &rep));
  if (!rep.ok()) return Status::corruption(store + ": " + rep.problems.front());
  *out = test::store_digest(store);
  return Status::ok();
}

constexpr int kPoints = 52;  // kill points per run (each costs a run and a resume)

// The threads this process runs now (/proc/self/status), 0 if unknown.
int threads_now() {
  std::FILE* f = std::fopen("/proc/self/status", "r");
  if (!f) return 0;
  char line[256];
  int n = 0;
  while (std::fgets(line, sizeof(line), f)) {
    if (std::sscanf(line, "Threads: %d", &n) == 1) break;
  }
  std::fclose(f);
  return n;
}

// The threads before any test ran: those the libraries start as they load (log4cplus's
// pool, through OpenVDB), which a child never needs.
const int kThreadsAtStart = threads_now();

class CrashLoop : public ::testing::Test {
 protected:
  void SetUp() override {
    // A child forked from a process whose earlier tests started thread pools (TBB's,
    // OpenEXR's) inherits the pools without their threads and can wait on them for ever:
    // run after such tests in one process, this test would hang, so it says why and
    // skips instead. ctest runs every test in a process of its own, where it runs.
    if (threads_now() > kThreadsAtStart) {
      GTEST_SKIP() << "earlier tests in this process started threads (" << threads_now() << " now, "
                   << kThreadsAtStart
                   << " at start); run the crash loops alone, e.g. with "
                      "--gtest_filter='CrashLoop.*', or through ctest";
    }
    o_ = test::synth_options(2, 64, 48, 8);
    ChildResult r = in_child([&](std::string*) {
      Capture cap;
      return synthesise(o_, d_ / "cap", &cap);
    });
    ASSERT_EQ(r.exit_code, 0) << r.text;
    ASSERT_TRUE(load_capture(d_ / "cap/capture.toml", &cap_).is_ok());
  }
  // A fresh copy of the base store (ingested once per test).
  std::string copy_base(const std::string& name) {
    if (!fs::exists(d_ / "base")) {
      ChildResult r = in_child(
          [&](std::string*) { return test::ingest_into(cap_, d_ / "base", Env::posix(), false); });
      EXPECT_EQ(r.exit_code, 0) << r.text;
    }
    fs::remove_all(d_ / name);
    fs::copy(d_ / "base", d_ / name, fs::copy_options::recursive);
    return d_ / name;
  }
  // The file operations of a run as the FaultInjectionEnv counts them.
  long count_ops(const std::function<Status(Env*)>& body) {
    ChildResult r = in_child([&](std::string* out) {
      FaultInjectionEnv env(Env::posix());
      HV_RETURN_IF_ERROR(body(&env));
      *out = std::to_string(env.ops());
      return Status::ok();
    });
    EXPECT_EQ(r.exit_code, 0) << r.text;
    return r.exit_code == 0 ? std::stol(r.text) : 0;
  }
  // Kills `body` at each point; after each, `check` sees the state and `resume` finishes.
  // Returns how many runs were really killed.
  int loop(const std::vector<long>& points, const std::function<std::string(long)>& prepare,
           const std::function<Status(Env*, const std::string&)>& body,
           const std::function<void(const std::string&, long)>& after_kill) {
    int killed = 0;
    for (long k : points) {
      const std::string name = prepare(k);
      ChildResult r = in_child([&](std::string*) {
        FaultInjectionEnv env(Env::posix());
        env.set_kill_at_op(k);
        return body(&env, name);
      });

      EXPECT_TRUE(r.killed || r.exit_code == 0) << "kill at op " << k << ": " << r.text;
      killed += r.killed;
      after_kill(name, k);
    }
    return killed;
  }

  // The job file NAME.toml, journalled to NAME.journal.
  Status run_named(const std::string& name, Env* env, bool resume) {
    return test::run_job_file(d_ / (name + ".toml"), env, resume, d_ / (name + ".journal"));
  }

  test::ScratchDir d_{"crashloop"};
  SynthOptions o_;
  Capture cap_;
};

TEST_F(CrashLoop, IngestKilledAtEveryFewOperationsResumesToTheSameStore) {
  const std::string ref = d_ / "ref";
  const long ops = count_ops([&](Env* env) { return test::ingest_into(cap_, ref, env, false); });
  ASSERT_GT(ops, 50);
  const std::set<std::string> states = test::state_digests(ref);
  const std::string want = test::store_digest(ref);
  const std::vector<long> points = kill_points(ops, kPoints, 1);
  int resumed = 0;
  const int killed = loop(
      points, [&](long k) { return d_ / ("k" + std::to_string(k)); },
      [&](Env* env, const std::string& store) {
        return test::ingest_into(cap_, store, env, false);
      },
      [&](const std::string& store, long k) {
        ChildResult seen = in_child([&](std::string* out) { return observe(store, out); });
        ASSERT_EQ(seen.exit_code, 0) << "kill at op " << k << ": " << seen.text;
        EXPECT_TRUE(states.count(seen.text))
            << "kill at op " << k << ": the store opens as a state no run makes";
        ChildResult again = in_child([&](std::string* out) {
          HV_RETURN_IF_ERROR(test::ingest_into(cap_, store, Env::posix(), true));
          *out = test::store_digest(store);
          return Status::ok();
        });
        ASSERT_EQ(again.exit_code, 0) << "resume after a kill at op " << k << ": " << again.text;
        EXPECT_EQ(again.text, want) << "resume after a kill at op " << k;
        resumed += again.text == want;
        fs::remove_all(store);
      });
  std::printf(
      "[ figures  ] ingest: %ld file operations; killed at %zu points (%d really killed), %d "
      "resumed "
      "bit-identical; %zu states a run passes through\n",
      ops, points.size(), killed, resumed, states.size());
  EXPECT_GE(killed, 50);
}

// An edit job: four store-writing steps, each one transaction. The synthetic figure
// walks from x = -1.1 at 0.55 m/s (ingest/synth/synth.cpp).
std::string edit_job(const std::string& store, double fps, int frames) {
  std::string spheres;
  for (int f = 0; f < frames; ++f) {
    spheres += (f ? ", " : "") + std::to_string(-1.1 + 0.55 * f / fps) + ", 1.0, -0.6, " +
               std::to_string(f);
  }
  return "[job]\nstore = \"" + store +
         "\"\n\n"
         "[[step]]\nop = \"ops.select\"\nname = \"fig\"\ntool = \"spheres\"\nradius = "
         "0.45\nspheres = [" +
         spheres +
         "]\n\n"
         "[[step]]\nop = \"edit.clone\"\nselection = \"fig\"\nselect_as = \"twin\"\ntime_shift = "
         "2\n"
         "translate = [0.5, 0, 0]\n\n"
         "[[step]]\nop = \"edit.transform\"\nselection = \"twin\"\nrotate = [0, 20, 0]\n\n"
         "[[step]]\nop = \"edit.delete\"\nselection = \"fig\"\n";
}

TEST_F(CrashLoop, EditJobKilledAnywhereOpensAsACommittedStepAndResumesToTheSameStore) {
  const std::string ref = copy_base("ref");
  test::write_text(d_ / "ref.toml", edit_job(ref, o_.fps, o_.frames));
  const long ops = count_ops([&](Env* env) { return run_named("ref", env, false); });
  ASSERT_GT(ops, 50);
  const std::set<std::string> states = test::state_digests(ref);
  const std::string want = test::store_digest(ref);
  ASSERT_GE(states.size(), 6u);  // no store, ingest, and the four steps
  const std::vector<long> points = kill_points(ops, kPoints, 2);
  int resumed = 0;
  const int killed = loop(
      points,
      [&](long k) {
        const std::string name = "e" + std::to_string(k);
        test::write_text(d_ / (name + ".toml"), edit_job(copy_base(name), o_.fps, o_.frames));
        return name;
      },
      [&](Env* env, const std::string& name) { return run_named(name, env, false); },
      [&](const std::string& name, long k) {
        ChildResult seen = in_child([&](std::string* out) { return observe(d_ / name, out); });
        ASSERT_EQ(seen.exit_code, 0) << "kill at op " << k << ": " << seen.text;
        EXPECT_TRUE(states.count(seen.text))
            << "kill at op " << k << ": the store opens as a state no run makes";
        ChildResult again = in_child([&](std::string* out) {
          HV_RETURN_IF_ERROR(run_named(name, Env::posix(), true));
          *out = test::store_digest(d_ / name);
          return Status::ok();
        });
        ASSERT_EQ(again.exit_code, 0) << "resume after a kill at op " << k << ": " << again.text;
        EXPECT_EQ(again.text, want) << "resume after a kill at op " << k;
        resumed += again.text == want;
        fs::remove_all(d_ / name);
      });
  std::printf(
      "[ figures  ] edit job: %ld file operations; killed at %zu points (%d really killed), %d "
      "resumed "
      "bit-identical\n",
      ops, points.size(), killed, resumed);
  EXPECT_GE(killed, 50);
}

TEST_F(CrashLoop, RenderJobKilledAnywhereLeavesTheStoreAndResumesToTheSameFrames) {
  const std::string store = copy_base("store");
  const std::string base = test::store_digest(store);
  fs::create_directories(d_ / "ref-out");
  test::write_text(d_ / "ref.toml", test::render_job(store, d_ / "ref-out", 4));
  const long ops = count_ops([&](Env* env) { return run_named("ref", env, false); });
  ASSERT_GT(ops, 50);
  const std::string want = test::folder_digest(d_ / "ref-out");
  const std::vector<long> points = kill_points(ops, kPoints, 3);
  int resumed = 0;
  const int killed = loop(
      points,
      [&](long k) {
        const std::string name = "r" + std::to_string(k);
        fs::create_directories(d_ / (name + "-out"));
        test::write_text(d_ / (name + ".toml"), test::render_job(store, d_ / (name + "-out"), 4));
        return name;
      },
      [&](Env* env, const std::string& name) { return run_named(name, env, false); },
      [&](const std::string& name, long k) {
        EXPECT_EQ(test::store_digest(store), base) << "kill at op " << k << " changed the store";
        ChildResult again =
            in_child([&](std::string*) { return run_named(name, Env::posix(), true); });
        ASSERT_EQ(again.exit_code, 0) << "resume after a kill at op " << k << ": " << again.text;
        const std::string got = test::folder_digest(d_ / (name + "-out"));
        EXPECT_EQ(got, want) << "resume after a kill at op " << k;
        resumed += got == want;
        fs::remove_all(d_ / (name + "-out"));
      });
  std::printf(
      "[ figures  ] render job: %ld file operations; killed at %zu points (%d really killed), %d "
      "resumed "
      "to identical frames\n",
      ops, points.size(), killed, resumed);
  EXPECT_GE(killed, 50);
}

}  // namespace
}  // namespace hv
