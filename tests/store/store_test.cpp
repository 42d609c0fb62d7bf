// Store transactions, visibility and reopen, on the in-memory Env.
#include "store/store.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <filesystem>

#include "tests/support/store_builder.h"
#include "tests/support/test_support.h"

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
  ASSERT_TRUE(env_->list_dir(path_, &before).is_ok());
  ASSERT_TRUE(s->begin_txn("ingest", "{}").is_ok());
  ASSERT_TRUE(write_frame(s.get(), 1, 2, 2).is_ok());
  ASSERT_TRUE(s->abort_txn().is_ok());
  std::vector<std::string> after;
  ASSERT_TRUE(env_->list_dir(path_, &after).is_ok());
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

TEST_F(StoreTest, WriterOpenRemovesOnlyItsOwnOrphanSegments) {
  std::string id;
  {
    std::unique_ptr<Store> s;
    ASSERT_TRUE(Store::create(env_.get(), path_, small_options(), 1 << 20, &s).is_ok());
    ASSERT_TRUE(s->begin_txn("ingest", "{}").is_ok());
    ASSERT_TRUE(write_frame(s.get(), 0, 1, 1).is_ok());
    ASSERT_TRUE(s->commit_txn().is_ok());
    id = s->summary().store_id;
  }
  ASSERT_EQ(id.size(), 16u);
  auto put = [&](const std::string& name, const std::string& bytes) {
    std::unique_ptr<WritableFile> f;
    ASSERT_TRUE(env_->new_writable_file(path_ + "/" + name, false, &f).is_ok());
    ASSERT_TRUE(f->append(bytes).is_ok());
    ASSERT_TRUE(f->close().is_ok());
  };
  put("000099.hvseg", "HVSEG002" + id + " partial");        // what a killed writer leaves
  put("000098.hvseg", "HVSEG002ffffffffffffffff partial");  // another store's: not ours to delete
  put("000097.hvseg", "HVSEG001 partial");                  // no store id: kept
  put("notes.tmp", "a user's file");
  auto w = open(OpenMode::kWriter);
  EXPECT_FALSE(env_->file_exists(path_ + "/000099.hvseg"));
  EXPECT_TRUE(env_->file_exists(path_ + "/000098.hvseg"));
  EXPECT_TRUE(env_->file_exists(path_ + "/000097.hvseg"));
  EXPECT_TRUE(env_->file_exists(path_ + "/notes.tmp"));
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

namespace hv {
namespace {

// tests/store/data/v1-store was written by hv's store at format 1 (before store ids,
// seals and CURRENT's checksum) with test::write_frame(frame 0, 2 tiles, seed 1) and
// (frame 1, 2 tiles, seed 2) in one transaction.
TEST(StoreFormat1, IsReadAndAWriterCarriesItForward) {
  test::ScratchDir dir("v1");
  const std::string path = dir / "store";
  std::filesystem::copy(std::string(HV_SOURCE_DIR) + "/tests/store/data/v1-store", path);
  std::vector<Hypersurfel> want;
  const Grid g = test::small_options().grid;
  for (int frame = 0; frame < 2; ++frame) {
    for (int i = 0; i < 2; ++i) {
      auto s = test::random_surfels(g, TileKey{i, 0, 0, 0}, 200 + 10 * i, (frame + 1) * 977 + i);
      for (Hypersurfel& h : s) {
        h.t = static_cast<float>(frame / g.fps);
        h.object = 0;                // version 1 blocks hold neither objects
        h.id = legacy_sample_id(h);  // nor ids: they read with the legacy hash
      }
      want.insert(want.end(), s.begin(), s.end());
    }
  }
  auto sorted = [](std::vector<Hypersurfel> v) {
    std::sort(v.begin(), v.end(), [](const Hypersurfel& a, const Hypersurfel& b) {
      return std::memcmp(&a, &b, sizeof(Hypersurfel)) < 0;
    });
    return v;
  };
  {
    std::unique_ptr<Store> s;
    ASSERT_TRUE(Store::open(Env::posix(), path, OpenMode::kReadOnly, 1 << 20, &s).is_ok());
    EXPECT_EQ(s->summary().format_version, 1);
    const auto got = sorted(test::all_surfels(*s));
    ASSERT_EQ(got.size(), want.size());
    EXPECT_EQ(std::memcmp(got.data(), sorted(want).data(), got.size() * sizeof(Hypersurfel)), 0);
  }
  {
    std::unique_ptr<Store> w;
    ASSERT_TRUE(Store::open(Env::posix(), path, OpenMode::kWriter, 1 << 20, &w).is_ok());
    EXPECT_EQ(w->summary().format_version, kStoreFormatVersion);
    ASSERT_TRUE(w->begin_txn("ingest", "{}").is_ok());
    ASSERT_TRUE(test::write_frame(w.get(), 2, 1, 3).is_ok());
    ASSERT_TRUE(w->commit_txn().is_ok());
  }
  std::unique_ptr<Store> s;
  ASSERT_TRUE(Store::open(Env::posix(), path, OpenMode::kReadOnly, 1 << 20, &s).is_ok());
  EXPECT_EQ(s->summary().format_version, kStoreFormatVersion);
  EXPECT_EQ(s->summary().hypersurfels, want.size() + 200);
  EXPECT_EQ(s->summary().frames.size(), 3u);
  EXPECT_TRUE(std::filesystem::exists(path + "/000001.hvseg")) << "format 1 segments stay";
  EXPECT_FALSE(std::filesystem::exists(path + "/MANIFEST-000001"))
      << "the superseded manifest goes";
}

}  // namespace
}  // namespace hv
