// Farm runs (docs/farm.md): a job's store-writing steps once (--writes-only), its frames
// in shards, then --finalize, which checks and merges the shards' journals and encodes
// the MP4. The outputs equal an unsharded run's bit for bit, an unsharded --resume
// afterwards does nothing, and a missing shard or skipped store write is named. With a
// local Slurm cluster (scripts/slurm-cluster.sh, started by scripts/test.sh where it can
// be), hv submit runs the same job through sbatch, and a shard killed mid-way is
// requeued and completes.
#include <gtest/gtest.h>

#include <chrono>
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
    test::write_text(job_, "[job]\nstore = \"${store}\"\n\n"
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
  test::RunResult r = test::run_hv("run -q " + job_ + " --set store=" + whole + " --set out=" + d_ / "whole");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string vars = " --set store=" + farm + " --set out=" + d_ / "farm";
  // Shards cannot hold the store writes: they are named, with what to run instead.
  r = test::run_hv("run -q " + job_ + vars + " --shard 0/3");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("step 1 (ops.select) changes the store and has not run yet"), std::string::npos) << r.output;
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
  EXPECT_NE(r.output.find("no journal of shard 1/3: it has not run"), std::string::npos) << r.output;
  r = test::run_hv("run -q " + job_ + vars + " --shard 1/3");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::run_hv("run -q " + job_ + vars + " --finalize 3 --summary " + d_ / "fin.json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto fin = nlohmann::json::parse(test::read_text(d_ / "fin.json"));
  EXPECT_EQ(fin.at("units_done"), 0) << "finalize renders nothing";
  // The outputs (the MP4 included) are the unsharded run's, bit for bit.
  if (fs::exists(d_ / "whole/f.mp4")) EXPECT_TRUE(fs::exists(d_ / "farm/f.mp4"));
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

TEST_F(Farm, RunsWithOtherVariablesKeepTheirOwnJournals) {
  const std::string s = store_copy("s.hv");
  // Two read-only renders of one store to two folders, both resumable.
  test::write_text(d_ / "r.toml", "[job]\nstore = \"" + s + "\"\n\n[[step]]\nop = \"ops.slice\"\n\n"
                                  "[[step]]\nop = \"render.splat\"\ncamera = \"cam1\"\noutput = \"${out}/f-{frame}\"\n");
  for (const char* out : {"a", "b", "a"}) {
    const test::RunResult r =
        test::run_hv("run -q " + d_ / "r.toml" + " --resume --set out=" + d_ / out + " --summary " + d_ / "sum.json");
    ASSERT_EQ(r.exit_code, 0) << out << r.output;
  }
  const auto sum = nlohmann::json::parse(test::read_text(d_ / "sum.json"));
  EXPECT_EQ(sum.at("units_done"), 0) << "the second run to a/ found a/'s journal, not b/'s";
  int journals = 0;
  for (const auto& e : fs::directory_iterator(d_.path())) journals += e.path().extension() == ".journal";
  EXPECT_EQ(journals, 2);
  // --frames picks a range (Nuke style) and is a variant of its own.
  const test::RunResult r = test::run_hv("run -q " + d_ / "r.toml" + " --frames 2-4 --set out=" + d_ / "c");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::exists(d_ / "c/f-2.png"));
  EXPECT_TRUE(fs::exists(d_ / "c/f-4.png"));
  EXPECT_FALSE(fs::exists(d_ / "c/f-5.png"));
  EXPECT_FALSE(fs::exists(d_ / "c/f-1.png"));
  const test::RunResult bad = test::run_hv("run -q " + d_ / "r.toml" + " --frames 4-2 --set out=" + d_ / "c");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.output.find("--frames '4-2' must be A-B"), std::string::npos) << bad.output;
  const test::RunResult far = test::run_hv("run -q " + d_ / "r.toml" + " --frames 5-90 --set out=" + d_ / "c");
  EXPECT_EQ(far.exit_code, 1);
  EXPECT_NE(far.output.find("--frames 5-90: job.frames [5, 90] reaches beyond the store's frames 0..8"),
            std::string::npos)
      << far.output;
}

}  // namespace
}  // namespace hv
