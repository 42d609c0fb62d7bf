// Edit steps in a job: kill -9 at many points of a select -> clone -> transform ->
// delete -> render job, then --resume, gives the store and the frames of an
// uninterrupted run, bit for bit; --resume after a finished run changes nothing; one and
// two threads give the same store; hv log lists the versions the steps made.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include "ingest/synth/synth.h"
#include "tests/support/synth_store.h"
#include "tests/support/test_support.h"

namespace hv {
namespace {

// The synthetic figure walks from x = -1.1 at 0.55 m/s (ingest/synth/synth.cpp).
std::string job_text(const std::string& store, const std::string& out, double fps, int frames) {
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
         "3\n"
         "scale = [-1, 1, 1]\npivot = [0, 0, -0.6]\n\n"
         "[[step]]\nop = \"edit.transform\"\nselection = \"twin\"\ntranslate = [0.2, 0, "
         "0.3]\nrotate = [0, 15, 0]\n\n"
         "[[step]]\nop = \"edit.delete\"\nselection = \"fig\"\n\n"
         "[[step]]\nop = \"ops.slice\"\n\n"
         "[[step]]\nop = \"render.splat\"\ncamera = \"orbit\"\nwidth = 96\nheight = 72\nexr = "
         "false\n"
         "output = \"" +
         out + "/f-{frame:03}\"\n";
}

TEST(EditJob, KilledAnywhereThenResumedIsBitIdenticalAndResumeAfterTheEndChangesNothing) {
  test::ScratchDir d("editjob");
  const SynthOptions o = test::synth_options(3, 160, 120, 10);
  test::SynthStore base(o);
  auto fresh = [&](const std::string& name) {
    std::filesystem::copy(base.store, d / name, std::filesystem::copy_options::recursive);
    std::filesystem::create_directories(d / (name + "-out"));
    test::write_text(d / (name + ".toml"),
                     job_text(d / name, d / (name + "-out"), o.fps, o.frames));
    return d / (name + ".toml");
  };
  const std::string ref_job = fresh("ref");
  const auto t0 = std::chrono::steady_clock::now();
  test::RunResult r = test::run_hv("run -q --threads 2 " + ref_job);
  const double run_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.find(" tiles"), std::string::npos) << "-q prints no progress: " << r.output;
  const std::string store_ref = test::store_digest(d / "ref");
  const std::string out_ref = test::folder_digest(d / "ref-out");

  // hv log: ingest, then one version per store-writing step.
  r = test::run_hv("log " + d / "ref");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* op : {"ingest", "ops.select (step 1", "edit.clone (step 2",
                         "edit.transform (step 3", "edit.delete (step 4"}) {
    EXPECT_NE(r.output.find(op), std::string::npos) << op << " in\n" << r.output;
  }

  // --resume after the end: every step is done already; nothing is applied twice.
  r = test::run_hv("run -q --resume --threads 2 " + ref_job);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(test::store_digest(d / "ref"), store_ref);
  EXPECT_EQ(test::folder_digest(d / "ref-out"), out_ref);

  // One thread: the same store and frames; --log-level info tells what each step did,
  // and without -q each store-writing step reports the tiles it has done.
  const std::string one = fresh("one");
  r = test::run_hv("run --threads 1 --log-level info " + one);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* line :
       {"step 1 (ops.select): selecting: done", "step 2 (edit.clone): cloning: done",
        "step 3 (edit.transform): moving: done", "step 4 (edit.delete): deleting: done"}) {
    EXPECT_NE(r.output.find(line), std::string::npos) << line << " in\n" << r.output;
  }
  for (const char* line :
       {"hv info: step 1 (ops.select): store version 2,",
        "hv info: step 2 (edit.clone): store version 3,", "committed version 3 (edit,",
        "hv info: 13 units to run (0 done already"}) {
    EXPECT_NE(r.output.find(line), std::string::npos) << line << " in\n" << r.output;
  }
  EXPECT_EQ(r.output.find("hv debug:"), std::string::npos) << r.output;
  r = test::run_hv("run -q --log-level loud " + one);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--log-level: loud not in {error,warn,info,debug}"), std::string::npos)
      << r.output;
  EXPECT_EQ(test::store_digest(d / "one"), store_ref);
  EXPECT_EQ(test::folder_digest(d / "one-out"), out_ref);

  // Killed at points spread over the uninterrupted run's time, then resumed.
  int killed = 0;
  for (int i = 0; i < 8; ++i) {
    const std::string name = "k" + std::to_string(i);
    const std::string job = fresh(name);
    const pid_t pid = test::spawn_hv({"run", "-q", "--threads", "2", job});
    ASSERT_GT(pid, 0);
    std::this_thread::sleep_for(
        std::chrono::microseconds(static_cast<int64_t>(1000 * run_ms * (0.05 + 0.11 * i))));
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    killed += WIFSIGNALED(status);
    r = test::run_hv("run -q --resume --threads 2 " + job);
    ASSERT_EQ(r.exit_code, 0) << name << ": " << r.output;
    EXPECT_EQ(test::store_digest(d / name), store_ref) << name;
    EXPECT_EQ(test::folder_digest(d / (name + "-out")), out_ref) << name;
  }
  std::printf(
      "[ figures  ] %d of 8 runs killed mid-way (the whole run: %.0f ms), each resumed to the "
      "uninterrupted result\n",
      killed, run_ms);
  EXPECT_GE(killed, 4);
}

}  // namespace
}  // namespace hv
