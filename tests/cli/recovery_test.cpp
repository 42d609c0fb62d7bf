// Recovery that tells the truth (docs/reliability.md, promises 2 and 4), through the hv
// binary on a store with three versions (ingest, a select that rewrites every tile, a
// clone): repair drops every transaction that depends on one it drops, so re-ingesting
// gives back the ingest bit for bit; repair after a damaged CURRENT keeps every version;
// hv check reads the blocks only earlier versions use; a manifest that lost whole
// committed records is damage (the segments they named say so), and repair sets those
// segments aside so the job can be rerun; an empty folder is "no store", not damage.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>

#include "ingest/synth/synth.h"
#include "store/src/manifest_log.h"
#include "store/version.h"
#include "tests/support/synth_store.h"
#include "tests/support/test_support.h"

namespace hv {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

std::map<std::string, std::string> files_of(const std::string& dir) {
  std::map<std::string, std::string> f;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.is_regular_file()) f[e.path().filename()] = test::read_text(e.path());
  }
  return f;
}

class RecoveryTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    base_ = new test::ScratchDir("recovery");
    const SynthOptions o = test::synth_options(2, 64, 48, 6);
    Capture cap;
    ASSERT_TRUE(synthesise(o, *base_ / "cap", &cap).is_ok());
    test::RunResult r = test::run_hv("ingest -q --checkpoint-frames 2 " +
                                     *base_ / "cap/capture.toml" + " " + *base_ / "store");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    ingest_digest_ = new std::string(test::store_digest(*base_ / "store"));
    test::write_text(*base_ / "job.toml", job_text(*base_ / "store"));
    r = test::run_hv("run -q " + *base_ / "job.toml");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    for (uint64_t v = 1; v <= 3; ++v)
      version_digests_[v] = test::store_digest(*base_ / "store", Env::posix(), v);
  }
  static void TearDownTestSuite() { delete base_; }
  // A select of everything at every frame (every block rewritten: the ingest's blocks
  // are then read by version 1 alone), then a clone of it.
  static std::string job_text(const std::string& store) {
    return "[job]\nstore = \"" + store +
           "\"\n\n[[step]]\nop = \"ops.select\"\nname = \"all\"\ntool = \"spheres\"\n"
           "radius = 100\nspheres = [0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0, 3, 0, 0, 0, 4, "
           "0, 0, 0, 5]\n\n[[step]]\nop = \"edit.clone\"\nselection = \"all\"\n"
           "select_as = \"twin\"\ntranslate = [0, 0, 2]\n";
  }
  void SetUp() override {
    fs::copy(*base_ / "store", store_, fs::copy_options::recursive);
    test::write_text(dir_ / "job.toml", job_text(store_));
  }
  std::string manifest() const {
    for (const auto& e : fs::directory_iterator(store_)) {
      if (e.path().filename().string().rfind("MANIFEST-", 0) == 0) return e.path();
    }
    return "";
  }
  // The offset of the first record of `type` (and of transaction `txn` if >= 0).
  size_t record_at(const std::string& data, const std::string& type, int64_t txn = -1,
                   size_t* size = nullptr) {
    ManifestScan scan;
    EXPECT_TRUE(scan_manifest("m", data, &scan).is_ok());
    for (const ManifestRecord& r : scan.records) {
      const json j = json::parse(r.payload);
      if (j.at("type") == type && (txn < 0 || j.value("txn", int64_t{-1}) == txn)) {
        if (size) *size = r.payload.size();
        return r.offset;
      }
    }
    ADD_FAILURE() << "no " << type << " record of txn " << txn;
    return 0;
  }
  static test::ScratchDir* base_;
  static std::string* ingest_digest_;
  static std::map<uint64_t, std::string> version_digests_;
  test::ScratchDir dir_{"recoverycase"};
  const std::string store_ = dir_ / "store";
};
test::ScratchDir* RecoveryTest::base_ = nullptr;
std::string* RecoveryTest::ingest_digest_ = nullptr;
std::map<uint64_t, std::string> RecoveryTest::version_digests_;

TEST_F(RecoveryTest, RepairDropsEveryTransactionAfterADroppedOneAndReingestGivesBackTheIngest) {
  // One flipped bit in the payload of the ingest's first checkpoint (transaction 1).
  const std::string man = manifest();
  std::string data = test::read_text(man);
  size_t size = 0;
  const size_t at = record_at(data, "checkpoint", 1, &size);
  data[at + 8 + size / 2] ^= 0x10;
  test::write_text(man, data);
  test::RunResult r = test::run_hv("check " + store_);
  EXPECT_EQ(r.exit_code, 5) << r.output;
  r = test::run_hv("check --repair " + store_);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("committed, but damage fell inside it"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("('select', "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("('edit', "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("which was dropped, so it may read or replace what that one wrote"),
            std::string::npos)
      << r.output;
  // Nothing of the select or clone survives to be counted twice after a re-ingest.
  r = test::run_hv("log --json " + store_);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(json::parse(r.output).size(), 0u) << r.output;
  r = test::run_hv("ingest -q --checkpoint-frames 2 " + *base_ / "cap/capture.toml" + " " + store_ +
                   " --resume");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(test::store_digest(store_), *ingest_digest_)
      << "repair + re-ingest is the ingest, bit for bit";
  // And the job reruns to the same three versions.
  r = test::run_hv("run -q " + dir_ / "job.toml");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(test::store_digest(store_), version_digests_[3]);
}

TEST_F(RecoveryTest, RepairAfterADamagedCurrentKeepsEveryVersion) {
  test::write_text(store_ + "/CURRENT", "hello\n");
  test::RunResult r = test::run_hv("info " + store_);
  EXPECT_EQ(r.exit_code, 5) << r.output;
  r = test::run_hv("check --repair " + store_);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.find("dropped:"), std::string::npos)
      << "nothing needed dropping: " << r.output;
  r = test::run_hv("log --json " + store_);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json log = json::parse(r.output);
  ASSERT_EQ(log.size(), 3u) << r.output;
  for (const json& v : log) EXPECT_TRUE(v.at("readable").get<bool>()) << v.dump();
  for (uint64_t v = 1; v <= 3; ++v)
    EXPECT_EQ(test::store_digest(store_, Env::posix(), v), version_digests_[v]) << v;
}

TEST_F(RecoveryTest, CheckReadsTheBlocksOnlyAnEarlierVersionUses) {
  // A segment version 1 reads and the latest does not (the select rewrote every tile).
  std::unique_ptr<Store> s;
  ASSERT_TRUE(Store::open_with_history(Env::posix(), store_, 1 << 20, &s).is_ok());
  Version v1;
  ASSERT_TRUE(s->version_at(1, &v1).is_ok());
  const std::set<uint64_t> latest = s->current()->segments();
  uint64_t only_v1 = 0;
  for (uint64_t id : v1.segments()) {
    if (!latest.count(id)) only_v1 = id;
  }
  std::string dbg;
  for (uint64_t id : v1.segments()) dbg += std::to_string(id) + " ";
  dbg += "| ";
  for (uint64_t id : latest) dbg += std::to_string(id) + " ";
  ASSERT_NE(only_v1, 0u) << "every segment of version 1 is still read by the latest: " << dbg;
  const std::string seg = s->segment_path(only_v1);
  s.reset();
  std::string bytes = test::read_text(seg);
  ASSERT_GT(bytes.size(), 8192u);
  for (size_t i = 4096; i < 8192; ++i) bytes[i] = 0;
  test::write_text(seg, bytes);
  test::RunResult r = test::run_hv("check " + store_);
  EXPECT_EQ(r.exit_code, 5) << r.output;
  EXPECT_NE(r.output.find(seg), std::string::npos) << r.output;
  r = test::run_hv("check --json " + store_);
  EXPECT_EQ(json::parse(r.output.substr(r.output.find('{'))).at("versions_checked").get<int>(), 3)
      << r.output;
}

TEST_F(RecoveryTest, AManifestThatLostWholeCommitsIsDamageAndRepairSetsTheirSegmentsAside) {
  // Cut the manifest where the clone's transaction begins: a clean record boundary, so it
  // reads like a crash, but the clone's sealed segments name a transaction the manifest
  // never saw.
  const std::string man = manifest();
  const std::string data = test::read_text(man);
  ManifestScan scan;
  ASSERT_TRUE(scan_manifest(man, data, &scan).is_ok());
  int64_t last_txn = -1;
  for (const ManifestRecord& rec : scan.records) {
    const json j = json::parse(rec.payload);
    if (j.at("type") == "txn_begin") last_txn = j.at("txn").get<int64_t>();
  }
  test::write_text(man, data.substr(0, record_at(data, "txn_begin", last_txn)));
  const auto before = files_of(store_);
  test::RunResult r = test::run_hv("info " + store_);
  EXPECT_EQ(r.exit_code, 5) << r.output;
  EXPECT_NE(r.output.find("never saw begin: whole records after version 2 are missing from the "
                          "manifest (lost commits)"),
            std::string::npos)
      << r.output;
  r = test::run_hv("run -q " + dir_ / "job.toml");
  EXPECT_EQ(r.exit_code, 5) << "a writer refuses: " << r.output;
  EXPECT_TRUE(files_of(store_) == before) << "the refused writer changed a file";
  r = test::run_hv("check " + store_);
  EXPECT_EQ(r.exit_code, 5) << r.output;
  r = test::run_hv("check --repair " + store_);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("its records are missing from the manifest (after version 2)"),
            std::string::npos)
      << r.output;
  for (const auto& [name, bytes] : before) {
    if (name.size() > 6 && name.substr(name.size() - 6) == ".hvseg") {
      EXPECT_TRUE(fs::exists(store_ + "/" + name)) << "repair removed " << name;
    }
  }
  r = test::run_hv("check " + store_);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(test::store_digest(store_), version_digests_[2]);
  // The job reruns: the clone is made again, the same as before the damage.
  r = test::run_hv("run -q --resume " + dir_ / "job.toml");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(test::store_digest(store_), version_digests_[3]);
}

TEST_F(RecoveryTest, ACutInsideTheLastRecordIsATornTailNotDamage) {
  // The limit of what a manifest can tell: the last record torn (what a crash does) reads
  // as the state before it, and nothing is lost that was committed.
  const std::string man = manifest();
  const std::string data = test::read_text(man);
  ManifestScan scan;
  ASSERT_TRUE(scan_manifest(man, data, &scan).is_ok());
  const ManifestRecord& last = scan.records.back();
  test::write_text(man, data.substr(0, last.offset + 8 + last.payload.size() / 2));
  test::RunResult r = test::run_hv("info --json " + store_);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(test::store_digest(store_), version_digests_[2])
      << "the clone's commit was torn: version 2";
}

TEST_F(RecoveryTest, AReaderWhoseVersionIsCompactedAwayIsToldSoNotCalledDamaged) {
  std::unique_ptr<Store> reader;
  ASSERT_TRUE(Store::open_version(Env::posix(), store_, 1, 1 << 20, &reader).is_ok());
  const test::RunResult r = test::run_hv("compact --keep 1 " + store_);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  Status failed;
  for (const TileKey& k : reader->tile_keys()) {
    TileCache::Handle h;
    failed = reader->read_tile(k, &h);
    if (!failed.is_ok()) break;
  }
  EXPECT_TRUE(failed.is_busy()) << failed.to_string();
  EXPECT_NE(failed.message().find("another hv rewrote the store while this one read version 1"),
            std::string::npos)
      << failed.message();
}

TEST_F(RecoveryTest, AnEmptyFolderIsNoStoreNotADamagedOne) {
  fs::create_directories(dir_ / "empty");
  const test::RunResult info = test::run_hv("info " + dir_ / "empty");
  const test::RunResult check = test::run_hv("check " + dir_ / "empty");
  EXPECT_NE(check.exit_code, 5) << check.output;
  EXPECT_EQ(check.exit_code, info.exit_code) << check.output << info.output;
  EXPECT_NE(check.output.find("no store here"), std::string::npos) << check.output;
}

}  // namespace
}  // namespace hv
