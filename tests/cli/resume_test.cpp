// kill -9 during ingest, then --resume: the result is bit-identical to an uninterrupted
// ingest, and the store read as before while the killed job was unfinished.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

#include <chrono>
#include <thread>

#include "ingest/synth/synth.h"
#include "tests/support/synth_store.h"
#include "tests/support/test_support.h"

namespace hv {
namespace {

// Frames checkpointed by the store's unfinished transaction (-1: none / unreadable).
long checkpointed(const std::string& store) {
  std::unique_ptr<Store> s;
  if (!Store::exists(Env::posix(), store)) return -1;
  if (!Store::open(Env::posix(), store, OpenMode::kReadOnly, 1 << 20, &s).is_ok()) return -1;
  const StoreSummary sum = s->summary();
  return sum.has_pending ? static_cast<long>(sum.pending.frames_done.size()) : -1;
}

// Runs `hv args...` and kills it with SIGKILL once `store` has at least `frames` frames
// checkpointed; returns the frames checkpointed when it died (-1 if it finished first).
long kill_when_checkpointed(const std::vector<std::string>& args, const std::string& store,
                            long frames) {
  const pid_t pid = test::spawn_hv(args);
  if (pid <= 0) return -1;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (checkpointed(store) < frames && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFSIGNALED(status) ? checkpointed(store) : -1;
}

TEST(Resume, KillNineThenResumeIsBitIdenticalToAnUninterruptedIngest) {
  test::ScratchDir d("resume");
  const SynthOptions o = test::synth_options(2, 320, 240, 40);
  Capture cap;
  ASSERT_TRUE(synthesise(o, d / "cap", &cap).is_ok());

  test::RunResult r = test::run_hv("ingest -q --threads 2 " + cap.path + " " + d / "clean");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string clean = test::store_digest(d / "clean");

  // Single-threaded with frequent checkpoints so that the kill lands mid-sequence.
  const long at_kill = kill_when_checkpointed(
      {"ingest", "-q", "--threads", "1", "--checkpoint-frames", "4", cap.path, d / "killed"},
      d / "killed", 8);
  ASSERT_GE(at_kill, 8) << "the ingest finished before it could be killed, or was killed early";
  std::printf("[ figures  ] killed with %ld of 40 frames checkpointed\n", at_kill);
  EXPECT_LT(at_kill, 40);
  EXPECT_EQ(test::store_hypersurfels(d / "killed"), 0u) << "a killed ingest is invisible";

  r = test::run_hv("ingest -q " + cap.path + " " + d / "killed");
  EXPECT_EQ(r.exit_code, 4) << "without --resume the unfinished ingest is refused: " << r.output;
  EXPECT_NE(r.output.find("--resume"), std::string::npos) << r.output;

  // The same manifest by another spelling of its path is the same capture.
  const std::string respelt = d / "cap/../cap/./capture.toml";
  r = test::run_hv("ingest --resume --threads 2 --summary " + d / "sum.json" + " " + respelt + " " +
                   d / "killed");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(test::read_text(d / "sum.json").find("\"frames_resumed\": " + std::to_string(at_kill)),
            std::string::npos);
  EXPECT_EQ(test::store_digest(d / "killed"), clean);

  // Killed before the store existed, or before the ingest's transaction began: --resume
  // has nothing to resume, so it starts, says so, and ends as an uninterrupted run.
  r = test::run_hv("ingest --resume --threads 2 " + cap.path + " " + d / "never");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("nothing to resume"), std::string::npos) << r.output;
  EXPECT_EQ(test::store_digest(d / "never"), clean);
  {
    std::unique_ptr<Store> s;
    StoreOptions so;
    so.grid.fps = cap.fps;
    so.grid.cell_size = 0.5 * cap.units_per_metre;
    ASSERT_TRUE(Store::create(Env::posix(), d / "empty", so, 1 << 20, &s).is_ok());
  }
  r = test::run_hv("ingest --resume --threads 2 " + cap.path + " " + d / "empty");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("no unfinished ingest to resume"), std::string::npos) << r.output;
  EXPECT_EQ(test::store_digest(d / "empty"), clean);
}

// The same guard for the lossy codec with steep surfaces clamped (both store more than
// bits: quantised positions and tilts, tangents scaled by bisection): one and two
// threads, and a killed ingest resumed, write the same store.
TEST(Resume, LossyClampedIngestIsTheSameAtAnyThreadCountAndAfterAKill) {
  test::ScratchDir d("resume-lossy");
  const SynthOptions o = test::synth_options(2, 320, 240, 40);
  Capture cap;
  ASSERT_TRUE(synthesise(o, d / "cap", &cap).is_ok());
  const std::string opts = "--codec lossy --grazing clamp ";
  test::RunResult r = test::run_hv("ingest -q --threads 2 " + opts + cap.path + " " + d / "two");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::run_hv("ingest -q --threads 1 " + opts + cap.path + " " + d / "one");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string two = test::store_digest(d / "two");
  EXPECT_EQ(test::store_digest(d / "one"), two);
  const long at_kill =
      kill_when_checkpointed({"ingest", "-q", "--threads", "1", "--checkpoint-frames", "4",
                              "--codec", "lossy", "--grazing", "clamp", cap.path, d / "killed"},
                             d / "killed", 8);
  ASSERT_GE(at_kill, 8) << "the ingest finished before it could be killed, or was killed early";
  EXPECT_LT(at_kill, 40);
  // The resume names the same options: the store's codec is its own, the grazing mode
  // is part of the capture's fingerprint.
  r = test::run_hv("ingest -q --resume --threads 2 --grazing drop " + cap.path + " " +
                   d / "killed");
  EXPECT_NE(r.exit_code, 0) << "a resume with other ingest options must be refused: " << r.output;
  EXPECT_NE(r.output.find("other options"), std::string::npos) << r.output;
  r = test::run_hv("ingest -q --resume --threads 2 " + opts + cap.path + " " + d / "killed");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(test::store_digest(d / "killed"), two);
  std::printf(
      "[ figures  ] lossy, clamped: killed with %ld of 40 frames checkpointed; resumed, one and "
      "two threads: "
      "the same store\n",
      at_kill);
}

}  // namespace
}  // namespace hv
