// Crash consistency: power cuts (dropping unsynced data) and failing disks at every
// point of a transaction leave a store that opens as the last committed version.
// After LevelDB's db/fault_injection_test.cc.
#include <gtest/gtest.h>

#include "store/fault_injection_env.h"
#include "tests/support/store_builder.h"
#include "tests/support/test_support.h"

namespace hv {
namespace {

using test::all_surfels;
using test::small_options;
using test::write_frame;

std::string digest(Env* env, const std::string& path) { return test::store_digest(path, env); }

class FaultInjectionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::unique_ptr<Store> s;
    ASSERT_TRUE(Store::create(&env_, path_, small_options(), 8 << 20, &s).is_ok());
    ASSERT_TRUE(s->begin_txn("ingest", "{}").is_ok());
    ASSERT_TRUE(write_frame(s.get(), 0, 3, 1).is_ok());
    ASSERT_TRUE(write_frame(s.get(), 1, 3, 2).is_ok());
    ASSERT_TRUE(s->commit_txn().is_ok());
    s.reset();
    committed_ = digest(&env_, path_);
  }
  std::unique_ptr<Env> mem_ = new_mem_env();
  FaultInjectionEnv env_{mem_.get()};
  const std::string path_ = "/db";
  std::string committed_;
};

TEST_F(FaultInjectionTest, PowerCutBeforeCheckpointLosesOnlyTheUnsyncedTransaction) {
  {
    std::unique_ptr<Store> s;
    ASSERT_TRUE(Store::open(&env_, path_, OpenMode::kWriter, 8 << 20, &s).is_ok());
    ASSERT_TRUE(s->begin_txn("ingest", "{}").is_ok());
    const Grid& g = s->options().grid;
    auto surfels = test::random_surfels(g, TileKey{0, 0, 0, 0}, 100, 9);
    ASSERT_TRUE(s->append_block(encode_tile_block(g, TileCodec::kZstd, 3, TileKey{0, 0, 0, 0},
                                                  surfels.data(), surfels.size()))
                    .is_ok());
    ASSERT_TRUE(env_.drop_unsynced_data().is_ok());  // the machine dies here
  }
  EXPECT_EQ(digest(&env_, path_), committed_);
  std::unique_ptr<Store> r;
  ASSERT_TRUE(Store::open(&env_, path_, OpenMode::kReadOnly, 1 << 20, &r).is_ok());
  ASSERT_TRUE(r->summary().has_pending) << "the txn_begin record was synced";
  EXPECT_TRUE(r->summary().pending.frames_done.empty());
}

TEST_F(FaultInjectionTest, PowerCutAfterCheckpointKeepsCheckpointedFramesPendingOnly) {
  {
    std::unique_ptr<Store> s;
    ASSERT_TRUE(Store::open(&env_, path_, OpenMode::kWriter, 8 << 20, &s).is_ok());
    ASSERT_TRUE(s->begin_txn("ingest", "{}").is_ok());
    ASSERT_TRUE(write_frame(s.get(), 2, 3, 3).is_ok());
    ASSERT_TRUE(env_.drop_unsynced_data().is_ok());
  }
  EXPECT_EQ(digest(&env_, path_), committed_) << "checkpointed frames stay invisible";
  std::unique_ptr<Store> w;
  ASSERT_TRUE(Store::open(&env_, path_, OpenMode::kWriter, 8 << 20, &w).is_ok());
  ASSERT_NE(w->pending_txn(), nullptr);
  EXPECT_EQ(w->pending_txn()->frames_done, (std::set<int32_t>{2}));
  ASSERT_TRUE(w->commit_txn().is_ok());
  EXPECT_EQ(w->summary().frames, (std::set<int32_t>{0, 1, 2}));
}

TEST_F(FaultInjectionTest, FailedFsyncMakesTheWriterStickyAndLosesNothingCommitted) {
  std::unique_ptr<Store> s;
  ASSERT_TRUE(Store::open(&env_, path_, OpenMode::kWriter, 8 << 20, &s).is_ok());
  ASSERT_TRUE(s->begin_txn("ingest", "{}").is_ok());
  env_.set_fail_sync(true);
  Status st = write_frame(s.get(), 2, 3, 3);
  EXPECT_TRUE(st.is_io_error()) << st.to_string();
  env_.set_fail_sync(false);
  EXPECT_FALSE(s->commit_txn().is_ok()) << "a writer that saw a failed fsync must not commit";
  s.reset();
  ASSERT_TRUE(env_.drop_unsynced_data().is_ok());
  EXPECT_EQ(digest(&env_, path_), committed_);
}

// Fails the n-th write for every n a two-frame transaction makes, then cuts power.
// The store must open as either the old version or the new one, and the new one
// exactly when commit_txn() reported success.
TEST_F(FaultInjectionTest, WriteFailureAtEveryPointLeavesOldOrNewVersion) {
  std::string full;
  {  // the reference result, written without faults on a copy
    std::unique_ptr<Env> mem2 = new_mem_env();
    FaultInjectionEnv env2(mem2.get());
    std::unique_ptr<Store> s;
    ASSERT_TRUE(Store::create(&env2, path_, small_options(), 8 << 20, &s).is_ok());
    ASSERT_TRUE(s->begin_txn("ingest", "{}").is_ok());
    ASSERT_TRUE(write_frame(s.get(), 0, 3, 1).is_ok());
    ASSERT_TRUE(write_frame(s.get(), 1, 3, 2).is_ok());
    ASSERT_TRUE(s->commit_txn().is_ok());
    ASSERT_TRUE(s->begin_txn("ingest", "{}").is_ok());
    ASSERT_TRUE(write_frame(s.get(), 2, 3, 3).is_ok());
    ASSERT_TRUE(write_frame(s.get(), 3, 3, 4).is_ok());
    ASSERT_TRUE(s->commit_txn().is_ok());
    s.reset();
    full = digest(&env2, path_);
  }
  ASSERT_NE(full, committed_);
  int saw_old = 0, saw_new = 0;
  for (long n = 0; n < 40; ++n) {
    std::unique_ptr<Env> mem = new_mem_env();
    FaultInjectionEnv env(mem.get());
    {
      std::unique_ptr<Store> s;
      ASSERT_TRUE(Store::create(&env, path_, small_options(), 8 << 20, &s).is_ok());
      ASSERT_TRUE(s->begin_txn("ingest", "{}").is_ok());
      ASSERT_TRUE(write_frame(s.get(), 0, 3, 1).is_ok());
      ASSERT_TRUE(write_frame(s.get(), 1, 3, 2).is_ok());
      ASSERT_TRUE(s->commit_txn().is_ok());
    }
    bool committed = false;
    {
      std::unique_ptr<Store> s;
      ASSERT_TRUE(Store::open(&env, path_, OpenMode::kWriter, 8 << 20, &s).is_ok());
      env.set_fail_appends_after(n);
      Status st = s->begin_txn("ingest", "{}");
      if (st.is_ok()) st = write_frame(s.get(), 2, 3, 3);
      if (st.is_ok()) st = write_frame(s.get(), 3, 3, 4);
      if (st.is_ok()) st = s->commit_txn();
      committed = st.is_ok();
      env.set_fail_appends_after(-1);
    }
    ASSERT_TRUE(env.drop_unsynced_data().is_ok());
    const std::string got = digest(&env, path_);
    if (committed) {
      EXPECT_EQ(got, full) << "n=" << n;
      ++saw_new;
    } else {
      EXPECT_EQ(got, committed_) << "n=" << n;
      ++saw_old;
    }
  }
  EXPECT_GT(saw_old, 5);
  EXPECT_GT(saw_new, 0);
}

}  // namespace
}  // namespace hv
