// A damaged store through the hv binary (issue 8): reported as damaged with exit 5, the
// file and the offset; a writer refuses before touching any file; hv check finds it.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>

#include "ingest/synth/synth.h"
#include "store/src/manifest_log.h"
#include "tests/support/synth_store.h"
#include "tests/support/test_support.h"

namespace hv {
namespace {

namespace fs = std::filesystem;

std::map<std::string, std::string> files_of(const std::string& dir) {
  std::map<std::string, std::string> f;
  for (const auto& e : fs::directory_iterator(dir))
    f[e.path().filename()] = test::read_text(e.path());
  return f;
}

class DamagedStoreTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    base_ = new test::ScratchDir("damaged");
    const SynthOptions o = test::synth_options(2, 64, 48, 8);
    Capture cap;
    ASSERT_TRUE(synthesise(o, *base_ / "cap", &cap).is_ok());
    const test::RunResult r = test::run_hv("ingest -q --checkpoint-frames 2 " +
                                           *base_ / "cap/capture.toml" + " " + *base_ / "store");
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  static void TearDownTestSuite() { delete base_; }
  void SetUp() override { fs::copy(*base_ / "store", store_, fs::copy_options::recursive); }
  std::string manifest() const {
    for (const auto& e : fs::directory_iterator(store_)) {
      if (e.path().filename().string().rfind("MANIFEST-", 0) == 0) return e.path();
    }
    return "";
  }
  std::string segment(int i) const {
    std::vector<std::string> segs;
    for (const auto& e : fs::directory_iterator(store_)) {
      if (e.path().extension() == ".hvseg") segs.push_back(e.path());
    }
    std::sort(segs.begin(), segs.end());
    return segs.at(i);
  }
  static test::ScratchDir* base_;
  test::ScratchDir dir_{"damagedcase"};
  const std::string store_ = dir_ / "store";
};
test::ScratchDir* DamagedStoreTest::base_ = nullptr;

TEST_F(DamagedStoreTest, AGoodStoreChecksClean) {
  const test::RunResult r = test::run_hv("check --json " + store_);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("\"ok\": true"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("\"blocks_checked\""), std::string::npos) << r.output;
}

TEST_F(DamagedStoreTest, AFlippedRecordLengthIsDamageAndTheResumingWriterDeletesNothing) {
  // The case the issue measured: record 3's length, top byte, bit 6; then a resuming ingest.
  const std::string man = manifest();
  std::string data = test::read_text(man);
  ManifestScan scan;
  ASSERT_TRUE(scan_manifest(man, data, &scan).is_ok());
  ASSERT_GE(scan.records.size(), 6u);
  const size_t at = scan.records[3].offset;
  data[at + 3] = static_cast<char>(data[at + 3] ^ 0x40);
  test::write_text(man, data);
  const auto before = files_of(store_);

  test::RunResult r = test::run_hv("info " + store_);
  EXPECT_EQ(r.exit_code, 5) << r.output;
  EXPECT_NE(r.output.find("hv info: error: " + man + ": damaged at offset " + std::to_string(at)),
            std::string::npos)
      << r.output;
  r = test::run_hv("ingest -q " + *base_ / "cap/capture.toml" + " " + store_ +
                   " --checkpoint-frames 2 --resume");
  EXPECT_EQ(r.exit_code, 5) << r.output;
  EXPECT_NE(r.output.find("damaged"), std::string::npos) << r.output;
  EXPECT_EQ(files_of(store_), before) << "a writer opened on a damaged store must not touch a file";
  r = test::run_hv("check " + store_);
  EXPECT_EQ(r.exit_code, 5) << r.output;
  EXPECT_NE(r.output.find("offset " + std::to_string(at)), std::string::npos) << r.output;
}

TEST_F(DamagedStoreTest, RepairThenResumeGivesBackTheStore) {
  const std::string good = test::store_digest(store_);
  const std::string man = manifest();
  std::string data = test::read_text(man);
  ManifestScan scan;
  ASSERT_TRUE(scan_manifest(man, data, &scan).is_ok());
  data[scan.records[3].offset + 3] ^= 0x40;  // inside the ingest's transaction
  test::write_text(man, data);
  test::RunResult r = test::run_hv("check --repair " + store_);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("dropped: transaction"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("ok after repair"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(man)) << "the damaged manifest is kept";
  // The ingest's transaction was dropped whole; ingesting again gives the same store.
  r = test::run_hv("ingest -q --resume --checkpoint-frames 2 " + *base_ / "cap/capture.toml" + " " +
                   store_);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(test::store_digest(store_), good);
}

TEST_F(DamagedStoreTest, ATruncatedOrFlippedSegmentIsDamageNotAnIoError) {
  const std::string seg = segment(1);
  const std::string data = test::read_text(seg);
  test::write_text(seg, data.substr(0, data.size() / 2));
  test::RunResult r = test::run_hv("check " + store_);
  EXPECT_EQ(r.exit_code, 5) << r.output;
  EXPECT_NE(r.output.find(seg), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("truncated"), std::string::npos) << r.output;

  std::string flipped = data;
  flipped[data.size() / 3] = static_cast<char>(flipped[data.size() / 3] ^ 0x01);
  test::write_text(seg, flipped);
  r = test::run_hv("check --json " + store_);
  EXPECT_EQ(r.exit_code, 5) << r.output;
  EXPECT_NE(r.output.find("checksum mismatch"), std::string::npos) << r.output;
}

TEST_F(DamagedStoreTest, AStoreWithoutCurrentIsDamagedAndIngestDoesNotStartOverIt) {
  fs::remove(store_ + "/CURRENT");
  const auto before = files_of(store_);
  test::RunResult r = test::run_hv("info " + store_);
  EXPECT_EQ(r.exit_code, 5) << r.output;
  EXPECT_NE(r.output.find("CURRENT is missing"), std::string::npos) << r.output;
  r = test::run_hv("ingest -q " + *base_ / "cap/capture.toml" + " " + store_);
  EXPECT_EQ(r.exit_code, 5) << r.output;
  EXPECT_EQ(files_of(store_), before)
      << "creating a store over a damaged one must not remove its segments";
}

}  // namespace
}  // namespace hv
