// Farm runs (docs/farm.md): a job's store-writing steps once (--writes-only), its frames
// in shards, then --finalize, which checks and merges the shards' journals and encodes
// the MP4. The outputs equal an unsharded run's bit for bit, an unsharded --resume
// afterwards does nothing, and a missing shard or skipped store write is named. With a
// local Slurm cluster (scripts/slurm-cluster.sh, started by scripts/test.sh where it can
// be), hv submit runs the same job through sbatch, and a shard killed mid-way is
// requeued and completes.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <thread>

#include "tests/support/synth_store.h"
#include "tests/support/test_support.h"

namespace hv {
namespace {

namespace fs = std::filesystem;

// Every file under root, by relative path, with its bytes' digest; the store folder and
// journals apart.
std::map<std::string, std::string> outputs(const std::string& root) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (!e.is_regular_file()) continue;
    out[fs::relative(e.path(), root).string()] = test::read_text(e.path().string());
  }
  return out;
}

class Farm : public ::testing::Test {
 protected:
  test::ScratchDir d_{"farm"};
  test::SynthStore base_{test::synth_options(2, 64, 48, 9)};
  std::string job_;
  // A copy of the store per run (the job edits it), and the job: a clone (a store
  // write), then a camera's frames as EXR, PNG and MP4.
  std::string store_copy(const std::string& name) {
    const std::string s = d_ / name;
    fs::copy(base_.store, s, fs::copy_options::recursive);
    return s;
  }
  void SetUp() override {
    job_ = d_ / "job.toml";
    test::write_text(
        job_,
        "[job]\nstore = \"${store}\"\n\n"
        "[[step]]\nop = \"ops.select\"\nname = \"all\"\ntool = \"marquee\"\ncamera = \"cam0\"\n"
        "rect = [10, 10, 40, 40]\n\n"
        "[[step]]\nop = \"edit.clone\"\nselection = \"all\"\ntranslate = [0.3, 0, 0.2]\n\n"
        "[[step]]\nop = \"ops.slice\"\n\n"
        "[[step]]\nop = \"render.splat\"\ncamera = \"cam1\"\nvideo = true\n"
        "output = \"${out}/f-{frame:03}\"\n");
  }
};

TEST_F(Farm, ShardsThenFinalizeEqualAnUnshardedRunAndResumeThenDoesNothing) {
  const std::string whole = store_copy("whole.hv"), farm = store_copy("farm.hv");
  test::RunResult r =
      test::run_hv("run -q " + job_ + " --set store=" + whole + " --set out=" + d_ / "whole");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string vars = " --set store=" + farm + " --set out=" + d_ / "farm";
  // Shards cannot hold the store writes: they are named, with what to run instead.
  r = test::run_hv("run -q " + job_ + vars + " --shard 0/3");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("step 1 (ops.select) changes the store and has not run yet"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("--writes-only"), std::string::npos) << r.output;
  r = test::run_hv("run -q " + job_ + vars + " --writes-only");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_FALSE(fs::exists(d_ / "farm")) << "--writes-only renders nothing";
  for (int i : {2, 0}) {
    r = test::run_hv("run -q " + job_ + vars + " --shard " + std::to_string(i) + "/3");
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  EXPECT_FALSE(fs::exists(d_ / "farm/f.mp4")) << "shards encode no MP4";
  // Shard 1 has not run: finalize names it and changes nothing.
  r = test::run_hv("run -q " + job_ + vars + " --finalize 3");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("no journal of shard 1/3: it has not run"), std::string::npos)
      << r.output;
  r = test::run_hv("run -q " + job_ + vars + " --shard 1/3");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::run_hv("run -q " + job_ + vars + " --finalize 3 --summary " + d_ / "fin.json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto fin = nlohmann::json::parse(test::read_text(d_ / "fin.json"));
  EXPECT_EQ(fin.at("units_done"), 0) << "finalize renders nothing";
  // The outputs (the MP4 included) are the unsharded run's, bit for bit.
  if (fs::exists(d_ / "whole/f.mp4")) {
    EXPECT_TRUE(fs::exists(d_ / "farm/f.mp4"));
  }
  const auto a = outputs(d_ / "whole"), b = outputs(d_ / "farm");
  EXPECT_EQ(a.size(), b.size());
  for (const auto& [name, bytes] : a) EXPECT_TRUE(b.count(name) && b.at(name) == bytes) << name;
  EXPECT_EQ(test::store_digest(whole), test::store_digest(farm)) << "the same store writes";
  // An unsharded --resume now does nothing.
  r = test::run_hv("run " + job_ + vars + " --resume --summary " + d_ / "again.json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto again = nlohmann::json::parse(test::read_text(d_ / "again.json"));
  EXPECT_EQ(again.at("units_done"), 0) << r.output;
  EXPECT_EQ(again.at("units_skipped"), again.at("units_total")) << r.output;
}

// Polls squeue until none of `ids` is queued or running (at most `seconds`).
bool wait_for_jobs(const std::vector<std::string>& ids, int seconds) {
  for (int i = 0; i < seconds * 4; ++i) {
    std::string list;
    for (const std::string& id : ids) list += (list.empty() ? "" : ",") + id;
    const test::RunResult q = test::run_command("squeue -h -j " + list + " -o %i 2>/dev/null");
    if (q.output.find_first_not_of(" \n") == std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(250));
  }
  return false;
}

TEST_F(Farm, SubmitRunsTheJobOnSlurmAndARequeuedShardCompletes) {
  if (!std::getenv("SLURM_CONF") || test::run_command("command -v sbatch").exit_code != 0) {
    GTEST_SKIP() << "no Slurm cluster (scripts/test.sh starts one with scripts/slurm-cluster.sh "
                    "where it can)";
  }
  // 21 frames at 960 x 720, so a shard is slow enough to be requeued mid-way.
  test::SynthStore base(test::synth_options(2, 64, 48, 21));
  const std::string whole = d_ / "whole.hv", farm = d_ / "farm.hv";
  fs::copy(base.store, whole, fs::copy_options::recursive);
  fs::copy(base.store, farm, fs::copy_options::recursive);
  std::string text = test::read_text(job_);
  text.replace(text.find("video = true"), 12, "video = true\nwidth = 960\nheight = 720");
  test::write_text(job_, text);
  test::RunResult r =
      test::run_hv("run -q " + job_ + " --set store=" + whole + " --set out=" + d_ / "whole");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::run_hv("submit " + job_ + " --shards 3 --json --set store=" + farm +
                   " --set out=" + d_ / "farm" + " --plan-dir " + d_ / "plan");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto ids = nlohmann::json::parse(r.output.substr(r.output.find('{')));
  const std::string array = ids.at("array");
  // Requeue shard 1 once it has finished two of its frames (as a preempted or failed
  // node would): it starts again and resumes from its journal.
  const std::string journal = job_ + "." + "*" + ".shard-1-of-3.journal";
  bool requeued = false;
  for (int i = 0; i < 600 && !requeued; ++i) {
    for (const auto& e : fs::directory_iterator(d_.path())) {
      const std::string name = e.path().filename().string();
      if (name.find(".shard-1-of-3.journal") == std::string::npos) continue;
      const std::string j = test::read_text(e.path().string());
      if (std::count(j.begin(), j.end(), '\n') >= 4) {  // run line, header, two frames
        requeued = test::run_command("scontrol requeue " + array + "_1").exit_code == 0;
      }
    }
    if (requeued) {
      // Slurm holds a requeued job back for two minutes (Reason=BeginTime) once it is
      // pending again; let it start now.
      for (int k = 0; k < 200; ++k) {
        const std::string job = test::run_command("scontrol show job " + array + "_1").output;
        if (job.find("JobState=PENDING") != std::string::npos &&
            job.find("Reason=BeginTime") != std::string::npos) {
          test::run_command("scontrol update JobId=" + array + "_1 StartTime=now");
          break;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
      }
    }
    if (!requeued) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_TRUE(requeued) << "shard 1 never reached two frames, or scontrol requeue failed";
  ASSERT_TRUE(wait_for_jobs({ids.value("writes", array), array, ids.at("finalize")}, 300))
      << "the farm run hung";
  ASSERT_TRUE(fs::exists(d_ / "plan/summary.json"))
      << "the finalize task did not run: " << test::read_text(d_ / "plan");
  const auto a = outputs(d_ / "whole"), b = outputs(d_ / "farm");
  EXPECT_EQ(a.size(), b.size());
  for (const auto& [name, bytes] : a) EXPECT_TRUE(b.count(name) && b.at(name) == bytes) << name;
  // Shard 1's log holds both tries; the second resumed.
  std::string log;
  for (const auto& e : fs::directory_iterator(d_ / "plan/logs")) {
    if (e.path().filename().string().rfind("shard-1-", 0) == 0)
      log = test::read_text(e.path().string());
  }
  std::printf("shard 1's log:\n%s", log.c_str());
  // The last try's summary line, "run: done X of Y units (N already done)": N counts the
  // two store writes (done before any shard) and the frames the first try finished, at
  // least the two it had journalled when it was requeued.
  const size_t last = log.rfind("run: done");
  ASSERT_NE(last, std::string::npos) << log;
  int done = -1, total = -1, already = -1;
  ASSERT_EQ(std::sscanf(log.c_str() + last, "run: done %d of %d units (%d already done)", &done,
                        &total, &already),
            3);
  if (requeued) {
    EXPECT_GE(already, 2 + 2) << "the requeued try resumed from its journal";
  }
  EXPECT_EQ(done + already, total);
}

// hv submit plans the job as the farm will run it before it writes or submits anything:
// a job that would fail in a shard (too little --mem for one frame; an output inside the
// store) fails here, naming the step; the scripts ask Slurm for the memory, are named
// after the job, and a task whose dependency failed is cancelled rather than left pending.
TEST_F(Farm, SubmitChecksThePlanFirstAndWritesWhatSlurmNeeds) {
  const std::string store = store_copy("plan.hv");
  const std::string plan = d_ / "plan";
  test::RunResult r = test::run_hv("submit " + job_ +
                                   " --shards 3 --dry-run --json --mem 700M --set store=" + store +
                                   " --set out=" + d_ / "out" + " --plan-dir " + plan);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto dry = nlohmann::json::parse(
      r.output.substr(r.output.find('{'), r.output.rfind('}') - r.output.find('{') + 1));
  ASSERT_EQ(dry.at("sbatch").size(), 3u) << r.output;
  const auto has = [](const nlohmann::json& argv, const std::string& word) {
    for (const auto& w : argv) {
      if (w.get<std::string>() == word) return true;
    }
    return false;
  };
  EXPECT_TRUE(has(dry.at("sbatch")[1], "--kill-on-invalid-dep=yes")) << dry.dump();
  EXPECT_TRUE(has(dry.at("sbatch")[2], "--kill-on-invalid-dep=yes")) << dry.dump();
  for (const char* script : {"writes.sh", "shards.sh", "finalize.sh"}) {
    const std::string text = test::read_text(plan + "/" + script);
    EXPECT_NE(text.find("#SBATCH --mem=828M\n"), std::string::npos) << script << ": 700 MiB + 128\n"
                                                                    << text;
  }
  EXPECT_NE(test::read_text(plan + "/shards.sh").find("#SBATCH --job-name=hv-job-shards\n"),
            std::string::npos);
  EXPECT_TRUE(fs::exists(store + "/CURRENT"));
  // Too little memory for one frame: refused before any script is written.
  fs::remove_all(plan);
  r = test::run_hv("submit " + job_ + " --shards 3 --dry-run --mem 2M --set store=" + store +
                   " --set out=" + d_ / "out" + " --plan-dir " + plan);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("step 4 (render.splat): --mem 2.0 MiB leaves"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("raise --mem (to at least"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(plan)) << "nothing written for a job that cannot run";
  // An output inside the store.
  r = test::run_hv("submit " + job_ + " --shards 3 --dry-run --set store=" + store +
                   " --set out=" + store + "/r" + " --plan-dir " + plan);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("lies inside the store"), std::string::npos) << r.output;

  if (!std::getenv("SLURM_CONF") || test::run_command("command -v sbatch").exit_code != 0) {
    GTEST_SKIP() << "no Slurm cluster: the failed-dependency half is skipped";
  }
  // Every task fails (the nodes' hv is /bin/false): the finalize task is cancelled, not
  // left pending for ever.
  r = test::run_hv("submit " + job_ + " --shards 2 --json --hv /bin/false --set store=" + store +
                   " --set out=" + d_ / "out" + " --plan-dir " + plan);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto ids = nlohmann::json::parse(r.output.substr(r.output.find('{')));
  EXPECT_TRUE(wait_for_jobs({ids.at("writes"), ids.at("array"), ids.at("finalize")}, 120))
      << "a task stayed queued after its dependency failed";
}

TEST_F(Farm, RunsWithOtherVariablesKeepTheirOwnJournals) {
  const std::string s = store_copy("s.hv");
  // Two read-only renders of one store to two folders, both resumable.
  test::write_text(
      d_ / "r.toml",
      "[job]\nstore = \"" + s +
          "\"\n\n[[step]]\nop = \"ops.slice\"\n\n"
          "[[step]]\nop = \"render.splat\"\ncamera = \"cam1\"\noutput = \"${out}/f-{frame}\"\n");
  for (const char* out : {"a", "b", "a"}) {
    const test::RunResult r =
        test::run_hv("run -q " + d_ / "r.toml" + " --resume --set out=" + d_ / out + " --summary " +
                     d_ / "sum.json");
    ASSERT_EQ(r.exit_code, 0) << out << r.output;
  }
  const auto sum = nlohmann::json::parse(test::read_text(d_ / "sum.json"));
  EXPECT_EQ(sum.at("units_done"), 0) << "the second run to a/ found a/'s journal, not b/'s";
  int journals = 0;
  for (const auto& e : fs::directory_iterator(d_.path()))
    journals += e.path().extension() == ".journal";
  EXPECT_EQ(journals, 2);
  // --dry-run: the plan and what is done, and nothing written (no journal, no folder).
  test::RunResult dry = test::run_hv("run " + d_ / "r.toml" + " --dry-run --set out=" + d_ / "a");
  ASSERT_EQ(dry.exit_code, 0) << dry.output;
  EXPECT_NE(dry.output.find("step 2 (render.splat): 9 units, 9 already done, first output " +
                            d_ / "a/f-0"),
            std::string::npos)
      << dry.output;
  dry = test::run_hv("run " + d_ / "r.toml" + " --dry-run --set out=" + d_ / "z");
  ASSERT_EQ(dry.exit_code, 0) << dry.output;
  EXPECT_NE(dry.output.find("9 units, 0 already done"), std::string::npos) << dry.output;
  EXPECT_FALSE(fs::exists(d_ / "z"));
  journals = 0;
  for (const auto& e : fs::directory_iterator(d_.path()))
    journals += e.path().extension() == ".journal";
  EXPECT_EQ(journals, 2) << "a dry run writes no journal";
  // A job piped in (-) runs like its file; errors name <stdin>.
  test::RunResult piped = test::run_hv("run -q - --set out=" + d_ / "e" + " --journal " +
                                       d_ / "e.log" + " < " + d_ / "r.toml");
  ASSERT_EQ(piped.exit_code, 0) << piped.output;
  EXPECT_TRUE(fs::exists(d_ / "e/f-8.png"));
  test::write_text(d_ / "bad.toml", "[job]\nstore = \"" + s + "\"\nfarmes = [0, 1]\n");
  piped = test::run_hv("run -q - < " + d_ / "bad.toml");
  EXPECT_EQ(piped.exit_code, 1);
  EXPECT_EQ(piped.output.rfind("hv run: error: <stdin>:3:", 0), 0u) << piped.output;
  // --frames picks a range (Nuke style) and is a variant of its own.
  const test::RunResult r =
      test::run_hv("run -q " + d_ / "r.toml" + " --frames 2-4 --set out=" + d_ / "c");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::exists(d_ / "c/f-2.png"));
  EXPECT_TRUE(fs::exists(d_ / "c/f-4.png"));
  EXPECT_FALSE(fs::exists(d_ / "c/f-5.png"));
  EXPECT_FALSE(fs::exists(d_ / "c/f-1.png"));
  const test::RunResult bad =
      test::run_hv("run -q " + d_ / "r.toml" + " --frames 4-2 --set out=" + d_ / "c");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.output.find("--frames '4-2' must be A-B"), std::string::npos) << bad.output;
  const test::RunResult far =
      test::run_hv("run -q " + d_ / "r.toml" + " --frames 5-90 --set out=" + d_ / "c");
  EXPECT_EQ(far.exit_code, 1);
  EXPECT_NE(
      far.output.find("--frames 5-90: job.frames [5, 90] reaches beyond the store's frames 0..8"),
      std::string::npos)
      << far.output;
}

}  // namespace
}  // namespace hv
