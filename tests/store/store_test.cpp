// Store transactions, visibility and reopen, on the in-memory Env.
#include "store/store.h"

#include <gtest/gtest.h>

#include "tests/support/store_builder.h"

namespace hv {
namespace {

using test::all_surfels;
using test::small_options;
using test::write_frame;

class StoreTest : public ::testing::Test {
 protected:
  std::unique_ptr<Env> env_ = new_mem_env();
  const std::string path_ = "/db";

  std::unique_ptr<Store> open(OpenMode mode = OpenMode::kReadOnly) {
    std::unique_ptr<Store> s;
    Status st = Store::open(env_.get(), path_, mode, 8 << 20, &s);
    EXPECT_TRUE(st.is_ok()) << st.to_string();
    return s;
  }
};

TEST_F(StoreTest, CommittedDataReadsBackBitExactAfterReopen) {
  std::vector<Hypersurfel> written;
  {
    std::unique_ptr<Store> s;
    ASSERT_TRUE(Store::create(env_.get(), path_, small_options(), 8 << 20, &s).is_ok());
    ASSERT_TRUE(s->begin_txn("ingest", "{}").is_ok());
    for (int f = 0; f < 6; ++f) ASSERT_TRUE(write_frame(s.get(), f, 3, f + 1).is_ok());
    ASSERT_TRUE(s->commit_txn().is_ok());
    written = all_surfels(*s);
  }
  auto r = open();
  const StoreSummary sum = r->summary();
  EXPECT_EQ(sum.frames.size(), 6u);
  EXPECT_EQ(sum.tiles, 6u);  // 3 tiles x 2 time cells (4 frames a cell)
  EXPECT_EQ(sum.blocks, 18u);
  EXPECT_EQ(sum.hypersurfels, written.size());
  EXPECT_GT(sum.bytes_on_disk, 0u);
  EXPECT_FALSE(sum.has_pending);
  const auto back = all_surfels(*r);
  ASSERT_EQ(back.size(), written.size());
  for (size_t i = 0; i < back.size(); ++i) ASSERT_EQ(back[i], written[i]) << i;
}

TEST_F(StoreTest, UncommittedTransactionIsInvisibleButResumable) {
  {
    std::unique_ptr<Store> s;
    ASSERT_TRUE(Store::create(env_.get(), path_, small_options(), 8 << 20, &s).is_ok());
    ASSERT_TRUE(s->begin_txn("ingest", "{\"fingerprint\":\"abc\"}").is_ok());
    ASSERT_TRUE(write_frame(s.get(), 0, 2, 1).is_ok());
    ASSERT_TRUE(write_frame(s.get(), 1, 2, 2).is_ok());
  }  // "killed": no commit
  auto r = open();
  const StoreSummary sum = r->summary();
  EXPECT_EQ(sum.hypersurfels, 0u);
  EXPECT_TRUE(sum.frames.empty());
  ASSERT_TRUE(sum.has_pending);
  EXPECT_EQ(sum.pending.kind, "ingest");
  EXPECT_EQ(sum.pending.frames_done, (std::set<int32_t>{0, 1}));
  r.reset();

  auto w = open(OpenMode::kWriter);
  ASSERT_NE(w->pending_txn(), nullptr);
  EXPECT_EQ(w->pending_txn()->meta, "{\"fingerprint\":\"abc\"}");
  EXPECT_TRUE(w->begin_txn("other", "{}").is_busy());
  ASSERT_TRUE(write_frame(w.get(), 2, 2, 3).is_ok());
  ASSERT_TRUE(w->commit_txn().is_ok());
  EXPECT_EQ(w->summary().frames, (std::set<int32_t>{0, 1, 2}));
  w.reset();
  EXPECT_EQ(open()->summary().blocks, 6u);
}

TEST_F(StoreTest, AbortRemovesTheTransactionsSegments) {
  std::unique_ptr<Store> s;
  ASSERT_TRUE(Store::create(env_.get(), path_, small_options(), 8 << 20, &s).is_ok());
  ASSERT_TRUE(s->begin_txn("ingest", "{}").is_ok());
  ASSERT_TRUE(write_frame(s.get(), 0, 2, 1).is_ok());
  ASSERT_TRUE(s->commit_txn().is_ok());
  std::vector<std::string> before;
  env_->list_dir(path_, &before);
  ASSERT_TRUE(s->begin_txn("ingest", "{}").is_ok());
  ASSERT_TRUE(write_frame(s.get(), 1, 2, 2).is_ok());
  ASSERT_TRUE(s->abort_txn().is_ok());
  std::vector<std::string> after;
  env_->list_dir(path_, &after);
  EXPECT_EQ(after.size(), before.size()) << "the aborted segment must be deleted";
  s.reset();
  auto r = open();
  EXPECT_EQ(r->summary().frames, (std::set<int32_t>{0}));
  EXPECT_FALSE(r->summary().has_pending);
}

TEST_F(StoreTest, SecondWriterIsRefusedWithAClearError) {
  std::unique_ptr<Store> a, b;
  ASSERT_TRUE(Store::create(env_.get(), path_, small_options(), 8 << 20, &a).is_ok());
  Status s = Store::open(env_.get(), path_, OpenMode::kWriter, 8 << 20, &b);
  EXPECT_TRUE(s.is_busy()) << s.to_string();
  EXPECT_NE(s.message().find("LOCK"), std::string::npos) << s.message();
  EXPECT_TRUE(Store::open(env_.get(), path_, OpenMode::kReadOnly, 8 << 20, &b).is_ok());
}

TEST_F(StoreTest, CreateRefusesAnExistingStoreAndBadGrid) {
  std::unique_ptr<Store> a;
  ASSERT_TRUE(Store::create(env_.get(), path_, small_options(), 1 << 20, &a).is_ok());
  a.reset();
  EXPECT_TRUE(Store::create(env_.get(), path_, small_options(), 1 << 20, &a).is_invalid_argument());
  StoreOptions bad = small_options();
  bad.grid.cell_size = 0;
  EXPECT_TRUE(Store::create(env_.get(), "/other", bad, 1 << 20, &a).is_invalid_argument());
  EXPECT_TRUE(Store::open(env_.get(), "/nothing", OpenMode::kReadOnly, 1 << 20, &a).is_not_found());
}

TEST_F(StoreTest, WriterOpenRemovesOrphanSegments) {
  {
    std::unique_ptr<Store> s;
    ASSERT_TRUE(Store::create(env_.get(), path_, small_options(), 1 << 20, &s).is_ok());
    ASSERT_TRUE(s->begin_txn("ingest", "{}").is_ok());
    ASSERT_TRUE(write_frame(s.get(), 0, 1, 1).is_ok());
    ASSERT_TRUE(s->commit_txn().is_ok());
  }
  std::unique_ptr<WritableFile> f;  // what a killed writer leaves: a segment nobody names
  ASSERT_TRUE(env_->new_writable_file(path_ + "/000099.hvseg", false, &f).is_ok());
  f->append("HVSEG001 partial");
  f->close();
  auto w = open(OpenMode::kWriter);
  EXPECT_FALSE(env_->file_exists(path_ + "/000099.hvseg"));
  ASSERT_TRUE(w->begin_txn("ingest", "{}").is_ok());
  ASSERT_TRUE(write_frame(w.get(), 1, 1, 2).is_ok());
  ASSERT_TRUE(w->commit_txn().is_ok());
  EXPECT_TRUE(env_->file_exists(path_ + "/000100.hvseg")) << "numbers never reused";
  EXPECT_EQ(all_surfels(*w).size(), w->summary().hypersurfels);
}

TEST_F(StoreTest, TileReadsGoThroughTheByteChargedCache) {
  std::unique_ptr<Store> s;
  ASSERT_TRUE(Store::create(env_.get(), path_, small_options(), 1 << 20, &s).is_ok());
  ASSERT_TRUE(s->begin_txn("ingest", "{}").is_ok());
  ASSERT_TRUE(write_frame(s.get(), 0, 2, 1).is_ok());
  ASSERT_TRUE(s->commit_txn().is_ok());
  const TileKey k{0, 0, 0, 0};
  TileCache::Handle a, b;
  ASSERT_TRUE(s->read_tile(k, &a).is_ok());
  ASSERT_TRUE(s->read_tile(k, &b).is_ok());
  EXPECT_EQ(&a.tile(), &b.tile());
  EXPECT_EQ(s->cache().hits(), 1u);
  EXPECT_EQ(s->cache().pinned_usage(), a.tile().charge());
  EXPECT_TRUE(s->read_tile(TileKey{9, 9, 9, 9}, &a).is_not_found());
}

}  // namespace
}  // namespace hv
