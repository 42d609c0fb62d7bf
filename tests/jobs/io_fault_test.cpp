// I/O faults (docs/reliability.md): an ingest, a job of edit steps and a render job meet
// EIO, a full disk (ENOSPC), a short write, a failed fsync or failing reads at points
// spread over their writes (FaultInjectionEnv). Each fault is one clear error naming the
// file; the store is left as a state an uninterrupted run passes through, with no
// damage; no torn or half-published output is left; and once the fault is gone, the
// resumed run ends bit-identical to an uninterrupted one. The real thing, a full tmpfs
// under the hv binary, is tests/cli/disk_full_test.cpp.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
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
using WriteFault = FaultInjectionEnv::WriteFault;

enum class Fault { kEio, kNoSpace, kShortWrite, kFsync, kReads };
const char* fault_name(Fault f) {
  switch (f) {
    case Fault::kEio:
      return "EIO on write";
    case Fault::kNoSpace:
      return "ENOSPC";
    case Fault::kShortWrite:
      return "short write";
    case Fault::kFsync:
      return "failed fsync";
    case Fault::kReads:
      return "EIO on read";
  }
  return "";
}

void inject(FaultInjectionEnv* env, Fault f, long at) {
  switch (f) {
    case Fault::kEio:
      env->set_fail_appends_after(at, WriteFault::kIO);
      break;
    case Fault::kNoSpace:
      env->set_fail_appends_after(at, WriteFault::kNoSpace);
      break;
    case Fault::kShortWrite:
      env->set_fail_appends_after(at, WriteFault::kShortWrite);
      break;
    case Fault::kFsync:
      env->set_fail_syncs_after(at);
      break;
    case Fault::kReads:
      env->set_fail_reads(true);
      break;
  }
}

Status run(const std::string& job_path, Env* env, bool resume) {
  return test::run_job_file(job_path, env, resume, job_path + ".journal");
}

class IoFault : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(synthesise(test::synth_options(2, 64, 48, 8), d_ / "cap", &cap_).is_ok());
    ASSERT_TRUE(test::ingest_into(cap_, d_ / "base", Env::posix(), false).is_ok());
  }
  std::string copy_base(const std::string& name) {
    fs::remove_all(d_ / name);
    fs::copy(d_ / "base", d_ / name, fs::copy_options::recursive);
    return d_ / name;
  }
  // For each fault at points spread over the reference run's appends or syncs: the run
  // fails with one line naming a file, `settled(name)` checks what it left, and the
  // resumed run (no fault) gives `want(name)` == the reference's.
  void loop(const std::vector<Fault>& faults,
            const std::function<std::string(const std::string&)>& prepare,
            const std::function<Status(Env*, const std::string&, bool resume)>& body,
            const std::function<void(const std::string&, const std::string& what)>& settled,
            const std::function<std::string(const std::string&)>& result) {
    const std::string ref = prepare("ref");
    FaultInjectionEnv counter(Env::posix());
    ASSERT_TRUE(body(&counter, ref, false).is_ok());
    const std::string want = result(ref);
    const long appends = counter.appends(), syncs = counter.syncs();
    int cases = 0, failed = 0;
    for (Fault f : faults) {
      const long n = f == Fault::kFsync ? syncs : appends;
      const std::vector<long> points = f == Fault::kReads
                                           ? std::vector<long>{0}
                                           : std::vector<long>{0, n / 4, n / 2, 3 * n / 4, n - 1};
      for (long at : points) {
        const std::string name = prepare("c" + std::to_string(cases++));
        const std::string what = std::string(fault_name(f)) + " after " + std::to_string(at) +
                                 " of " + std::to_string(n);
        FaultInjectionEnv env(Env::posix());
        inject(&env, f, at);
        const Status s = body(&env, name, false);
        if (!s.is_ok()) {
          ++failed;
          EXPECT_NE(s.message().find("(injected"), std::string::npos)
              << what << ": " << s.to_string();
          EXPECT_EQ(s.message().find('\n'), std::string::npos)
              << what << ": not one line: " << s.to_string();
          EXPECT_TRUE(s.is_io_error()) << what << ": " << s.to_string();
        }
        settled(name, what);
        const Status again = body(Env::posix(), name, true);
        ASSERT_TRUE(again.is_ok()) << what << ": resume: " << again.to_string();
        EXPECT_EQ(result(name), want) << what << ": resumed";
      }
    }
    std::printf(
        "[ figures  ] %d faults injected (%ld appends, %ld syncs in a clean run), %d made the run "
        "fail, "
        "each resumed to the clean result\n",
        cases, appends, syncs, failed);
    EXPECT_GE(failed, cases - 2);  // a fault at the very last write may fall after the work is done
  }

  test::ScratchDir d_{"iofault"};
  Capture cap_;
};

void expect_clean_store(const std::string& store, const std::set<std::string>& states,
                        const std::string& what) {
  if (!fs::exists(fs::path(store) / "CURRENT")) return;
  CheckReport rep;
  ASSERT_TRUE(check_store(Env::posix(), store, &rep).is_ok()) << what;
  EXPECT_TRUE(rep.ok()) << what << ": " << (rep.problems.empty() ? "" : rep.problems.front());
  EXPECT_TRUE(states.count(test::digest_or_none(store)))
      << what << ": the store is in a state no run makes";
}

TEST_F(IoFault, IngestFailsCleanlyAndResumesOnEveryWriteFault) {
  std::set<std::string> states;
  loop(
      {Fault::kEio, Fault::kNoSpace, Fault::kShortWrite, Fault::kFsync},
      [&](const std::string& name) {
        fs::remove_all(d_ / name);
        return d_ / name;
      },
      [&](Env* env, const std::string& store, bool resume) {
        return test::ingest_into(cap_, store, env, resume);
      },
      [&](const std::string& store, const std::string& what) {
        if (states.empty()) states = test::state_digests(d_ / "ref");
        expect_clean_store(store, states, what);
      },
      test::digest_or_none);
}

std::string edit_job(const std::string& store) {
  return "[job]\nstore = \"" + store +
         "\"\n\n"
         "[[step]]\nop = \"ops.select\"\nname = \"fig\"\ntool = \"spheres\"\nradius = 0.45\n"
         "spheres = [-1.1, 1.0, -0.6, 0, -1.0, 1.0, -0.6, 4]\n\n"
         "[[step]]\nop = \"edit.clone\"\nselection = \"fig\"\nselect_as = \"twin\"\ntime_shift = "
         "2\n"
         "translate = [0.5, 0, 0]\n\n"
         "[[step]]\nop = \"edit.delete\"\nselection = \"fig\"\n";
}

TEST_F(IoFault, EditJobFailsCleanlyAndResumesOnEveryFault) {
  std::set<std::string> states;
  loop(
      {Fault::kEio, Fault::kNoSpace, Fault::kShortWrite, Fault::kFsync, Fault::kReads},
      [&](const std::string& name) {
        const std::string store = copy_base(name);
        test::write_text(d_ / (name + ".toml"), edit_job(store));
        return name;
      },
      [&](Env* env, const std::string& name, bool resume) {
        return run(d_ / (name + ".toml"), env, resume);
      },
      [&](const std::string& name, const std::string& what) {
        if (states.empty()) states = test::state_digests(d_ / "ref");
        expect_clean_store(d_ / name, states, what);
      },
      [&](const std::string& name) { return test::digest_or_none(d_ / name); });
}

TEST_F(IoFault, RenderJobLeavesNoTornOutputAndResumesOnEveryFault) {
  const std::string store = copy_base("store");
  const std::string before = test::store_digest(store);
  loop(
      {Fault::kEio, Fault::kNoSpace, Fault::kShortWrite, Fault::kFsync, Fault::kReads},
      [&](const std::string& name) {
        fs::remove_all(d_ / (name + "-out"));
        fs::create_directories(d_ / (name + "-out"));
        test::write_text(d_ / (name + ".toml"), test::render_job(store, d_ / (name + "-out"), 3));
        return name;
      },
      [&](Env* env, const std::string& name, bool resume) {
        return run(d_ / (name + ".toml"), env, resume);
      },
      [&](const std::string& name, const std::string& what) {
        EXPECT_EQ(test::store_digest(store), before) << what << ": the render changed the store";
        // Every output left is whole: byte-identical to the clean run's file of that name.
        for (const auto& e : fs::directory_iterator(d_ / (name + "-out"))) {
          const std::string file = e.path().filename();
          EXPECT_TRUE(fs::exists(d_ / ("ref-out/" + file))) << what << ": left " << file;
          if (fs::exists(d_ / ("ref-out/" + file))) {
            EXPECT_EQ(test::read_text(e.path()), test::read_text(d_ / ("ref-out/" + file)))
                << what << ": torn " << file;
          }
        }
      },
      [&](const std::string& name) { return test::folder_digest(d_ / (name + "-out")); });
}

}  // namespace
}  // namespace hv
