// No output lands in a store (docs/reliability.md): an output, journal or summary path
// inside a store the job reads or writes (its files, names it may create, its clipboards;
// through "..", or a symbolic link) is refused before anything runs, naming the step and
// option, and the store stays bit for bit as it was; two outputs of one job that are one
// file are refused naming both steps. Paths beside a store (st2/, st-renders/) are fine.
#include <gtest/gtest.h>

#include <filesystem>

#include "tests/support/synth_store.h"

namespace hv {
namespace {

namespace fs = std::filesystem;

class OutputPathsTest : public ::testing::Test {
 protected:
  static test::SynthStore& base() {
    static test::SynthStore* s = new test::SynthStore(test::synth_options(2, 64, 48, 3));
    return *s;
  }
  test::ScratchDir d_{"outpaths"};
  std::string store_ = d_ / "st";
  std::string digest_;
  std::string current_;

  void SetUp() override {
    fs::copy(base().store, store_, fs::copy_options::recursive);
    digest_ = test::store_digest(store_);
    current_ = test::read_text(store_ + "/CURRENT");
  }

  std::string job(const std::string& steps, const std::string& store = "") {
    const std::string path = d_ / "j.toml";
    test::write_text(path,
                     "[job]\nstore = \"" + (store.empty() ? store_ : store) + "\"\n\n" + steps);
    return path;
  }
  static std::string points(const std::string& output) {
    return "[[step]]\nop = \"ops.slice\"\n\n[[step]]\nop = \"export.points\"\noutput = \"" +
           output + "\"\n";
  }
  // One output in all (a hyperplane slice does not move with the frame): a plain name.
  static std::string points_once(const std::string& output) {
    return "[[step]]\nop = \"ops.slice\"\nkind = \"hyperplane\"\n\n[[step]]\nop = "
           "\"export.points\"\noutput = \"" +
           output + "\"\n";
  }
  // The run is refused with `words` in its one line, and the store and its CURRENT are
  // as they were.
  void expect_refused(const std::string& args, const std::string& words) {
    const test::RunResult r = test::run_hv(args);
    EXPECT_EQ(r.exit_code, 1) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(words), std::string::npos) << args << "\n" << r.output;
    EXPECT_EQ(test::read_text(store_ + "/CURRENT"), current_) << args;
    EXPECT_EQ(test::store_digest(store_), digest_) << args;
    EXPECT_EQ(test::run_hv("check -q " + store_).exit_code, 0) << args;
  }
};

TEST_F(OutputPathsTest, AnOutputInsideTheStoreIsRefusedBeforeAnythingRuns) {
  for (const std::string& out :
       {store_ + "/CURRENT", store_ + "/000001.hvseg", store_ + "/MANIFEST-{frame:06}",
        store_ + "/renders/f-{frame}.ply", store_ + "/clipboard/actor/f-{frame}.ply",
        d_ / "elsewhere/../st/f-{frame}.ply", store_}) {
    const std::string steps =
        out.find("{frame") == std::string::npos ? points_once(out) : points(out);
    expect_refused("run -q " + job(steps), "step 2 (export.points) option 'output' at frame 0: ");
    expect_refused("run -q --dry-run " + job(steps), "lies inside the store " + store_);
  }
  // Through a symbolic link to the store.
  fs::create_directory_symlink(store_, d_ / "link");
  expect_refused("run -q " + job(points(d_ / "link/f-{frame}.ply")), "lies inside the store");
  // A render's files (OUTPUT.exr, OUTPUT.png) and its MP4.
  expect_refused(
      "run -q " +
          job("[[step]]\nop = \"ops.slice\"\n\n[[step]]\nop = \"render.splat\"\ncamera = \"cam0\"\n"
              "output = \"" +
              store_ + "/f-{frame}\"\n"),
      "step 2 (render.splat) option 'output' at frame 0: " + store_ +
          "/f-0.exr lies inside the store");
  // The job's journal and summary.
  const std::string ok_job = job(points(d_ / "pts/f-{frame}.ply"));
  expect_refused("run -q --journal " + store_ + "/j.journal " + ok_job,
                 "--journal: " + store_ + "/j.journal lies inside");
  expect_refused("run -q --summary " + store_ + "/MANIFEST-000009 " + ok_job, "--summary: ");
  // hv ingest's summary.
  {
    const test::RunResult r = test::run_hv("ingest -q " + base().capture.path + " " + store_ +
                                           " --summary " + store_ + "/CURRENT");
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find("--summary: " + store_ + "/CURRENT lies inside the store"),
              std::string::npos)
        << r.output;
    EXPECT_EQ(test::read_text(store_ + "/CURRENT"), current_);
  }
  // A store a paste reads is a store too.
  fs::copy(base().store, d_ / "other", fs::copy_options::recursive);
  const std::string other_digest = test::store_digest(d_ / "other");
  {
    const test::RunResult r = test::run_hv(
        "run -q " + job("[[step]]\nop = \"edit.paste\"\nfrom = \"" + d_ / "other" +
                        "\"\nselect_as = \"p\"\n\n" + points(d_ / "other/f-{frame}.ply")));
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find("lies inside the store " + d_ / "other"), std::string::npos)
        << r.output;
    EXPECT_EQ(test::store_digest(d_ / "other"), other_digest);
    EXPECT_EQ(test::store_digest(store_), digest_) << "the paste did not run either";
  }
  // Beside the store (a name that starts like it) is fine.
  for (const std::string& out : {d_ / "st2/f-{frame}.ply", d_ / "st-renders/f-{frame}.ply"}) {
    const test::RunResult r = test::run_hv("run -q " + job(points(out)));
    EXPECT_EQ(r.exit_code, 0) << out << "\n" << r.output;
  }
  EXPECT_TRUE(fs::exists(d_ / "st2/f-2.ply"));
  EXPECT_EQ(test::store_digest(store_), digest_);
}

TEST_F(OutputPathsTest, TwoOutputsOfOneJobThatAreOneFileAreRefusedNamingBoth) {
  const std::string a = d_ / "out/f-{frame}";
  // Two renders with one output; a render and a point export that write the same file.
  for (const std::string& second :
       {"[[step]]\nop = \"render.splat\"\ncamera = \"cam1\"\noutput = \"" + a + "\"\n",
        "[[step]]\nop = \"export.points\"\noutput = \"" + a + ".exr\"\n"}) {
    const std::string steps =
        "[[step]]\nop = \"ops.slice\"\n\n[[step]]\nop = \"render.splat\"\ncamera = \"cam0\"\n"
        "output = \"" +
        a + "\"\n\n" + second;
    const test::RunResult r = test::run_hv("run -q " + job(steps));
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find(": step 3 ("), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(d_ / "out/f-0.exr is also written by "), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(": step 2 (render.splat) option 'output' at frame 0"),
              std::string::npos)
        << r.output;
    EXPECT_FALSE(fs::exists(d_ / "out/f-0.exr")) << "refused before anything ran";
  }
  // Outputs that collide at one frame only: a per-frame pattern and a one-off slice's name.
  const std::string steps =
      "[[step]]\nop = \"ops.slice\"\n\n[[step]]\nop = \"export.points\"\noutput = \"" +
      d_ / "p/x{frame}.ply" +
      "\"\n\n[[step]]\nop = \"ops.slice\"\nkind = \"hyperplane\"\nnormal = [0, 0, 1, 0]\n"
      "\n[[step]]\nop = \"export.points\"\noutput = \"" +
      d_ / "p/x2.ply" + "\"\n";
  const test::RunResult r = test::run_hv("run -q " + job(steps));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(d_ / "p/x2.ply is also written by "), std::string::npos) << r.output;
  // An output on the journal.
  const test::RunResult j =
      test::run_hv("run -q --journal " + d_ / "p/x1.ply " + job(points(d_ / "p/x{frame}.ply")));
  EXPECT_EQ(j.exit_code, 1) << j.output;
  EXPECT_NE(j.output.find("is also written by --journal"), std::string::npos) << j.output;
}

TEST_F(OutputPathsTest, AShardsDryRunShowsItsOwnFirstOutput) {
  const test::RunResult r =
      test::run_hv("run --dry-run --shard 1/3 " + job(points(d_ / "p/f-{frame}.ply")));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("first output " + d_ / "p/f-1.ply"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace hv
