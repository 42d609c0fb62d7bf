// Store versions (docs/format/store.md, "Versions"): every commit stays readable until
// hv compact, a reader pins the version it started on, revert is a new version that
// reads as an old one, and compact frees exactly the bytes only dropped versions used.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>

#include "store/fault_injection_env.h"
#include "store/store.h"
#include "tests/support/store_builder.h"

namespace hv {
namespace {

using test::all_surfels;
using test::random_surfels;
using test::small_options;
using test::write_frame;

class VersionTest : public ::testing::Test {
 protected:
  std::unique_ptr<Env> env_ = new_mem_env();
  const std::string path_ = "/db";
  std::vector<std::vector<Hypersurfel>> contents_;  // [n]: all samples of version n

  // v1: ingest of frames 0-3 (three tiles); v2: tile 0 rewritten; v3: frame 4 added;
  // v4: tiles 1 and 2 rewritten (so the ingest's segments for frames 0-3 are history).
  // Each version's content is recorded as committed.
  void build() {
    std::unique_ptr<Store> s;
    ASSERT_TRUE(Store::create(env_.get(), path_, small_options(), 8 << 20, &s).is_ok());
    contents_.push_back({});
    ASSERT_TRUE(s->begin_txn("ingest", "{}").is_ok());
    for (int f = 0; f < 4; ++f) ASSERT_TRUE(write_frame(s.get(), f, 3, f + 1).is_ok());
    commit(s.get());
    rewrite_tile(s.get(), 0, 50);
    ASSERT_TRUE(s->begin_txn("ingest", "{}").is_ok());
    ASSERT_TRUE(write_frame(s.get(), 4, 3, 60).is_ok());
    commit(s.get());
    rewrite_tile(s.get(), 1, 70, 2);
  }
  void commit(Store* s) {
    s->set_commit_note("{\"v\":" + std::to_string(contents_.size()) + "}");
    ASSERT_TRUE(s->commit_txn().is_ok());
    contents_.push_back(all_surfels(*s));
  }
  void rewrite_tile(Store* s, int x, uint32_t seed, int x_last = -1) {
    const Grid& g = s->options().grid;
    ASSERT_TRUE(s->begin_txn("edit", "{}").is_ok());
    for (int i = x; i <= std::max(x, x_last); ++i) {
      const TileKey key{i, 0, 0, 0};
      auto surfels = random_surfels(g, key, 120, seed + i);
      ASSERT_TRUE(s->replace_tile(key).is_ok());
      ASSERT_TRUE(s->append_block(encode_tile_block(g, s->options().codec, 3, key, surfels.data(),
                                                    surfels.size()))
                      .is_ok());
    }
    commit(s);
  }
  std::unique_ptr<Store> at(uint64_t n) {
    std::unique_ptr<Store> s;
    Status st = Store::open_version(env_.get(), path_, n, 8 << 20, &s);
    EXPECT_TRUE(st.is_ok()) << st.to_string();
    return s;
  }
  std::unique_ptr<Store> writer() {
    std::unique_ptr<Store> s;
    Status st = Store::open(env_.get(), path_, OpenMode::kWriter, 8 << 20, &s);
    EXPECT_TRUE(st.is_ok()) << st.to_string();
    return s;
  }
  uint64_t segment_bytes() {
    std::vector<std::string> names;
    EXPECT_TRUE(env_->list_dir(path_, &names).is_ok());
    uint64_t total = 0;
    for (const std::string& n : names) {
      uint64_t size = 0;
      if (n.size() > 6 && n.substr(n.size() - 6) == ".hvseg" &&
          env_->file_size(path_ + "/" + n, &size).is_ok()) {
        total += size;
      }
    }
    return total;
  }
  void expect_reads_as(Store* s, uint64_t n, const std::string& what) {
    const auto got = all_surfels(*s);
    ASSERT_EQ(got.size(), contents_.at(n).size()) << what << ": version " << n;
    EXPECT_TRUE(got == contents_[n]) << what << ": version " << n << " differs";
  }
};

TEST_F(VersionTest, EveryVersionReadsBitExactAsCommittedAfterReopenAndRewrite) {
  build();
  ASSERT_EQ(contents_.size(), 5u);
  for (uint64_t n = 1; n <= 4; ++n) {
    auto s = at(n);
    expect_reads_as(s.get(), n, "read-only open");
    EXPECT_EQ(s->summary().viewing, n);
    EXPECT_EQ(s->summary().version, 4u);
  }
  EXPECT_NE(contents_[1], contents_[2]) << "the versions must differ for the test to mean anything";
  EXPECT_EQ(at(2)->frames().size(), 4u);
  EXPECT_EQ(at(3)->frames().size(), 5u);
  // A writer's open rewrites the manifest; every version must survive it, twice.
  writer();
  writer();
  for (uint64_t n = 1; n <= 4; ++n) expect_reads_as(at(n).get(), n, "after two writer opens");
  auto w = writer();
  EXPECT_EQ(w->history().size(), 4u);
  EXPECT_EQ(w->history()[2].note, "{\"v\":3}");
}

TEST_F(VersionTest, AReaderKeepsTheVersionItPinnedWhileTheWriterCommits) {
  build();
  auto w = writer();
  std::shared_ptr<const Version> pinned = w->current();
  rewrite_tile(w.get(), 2, 90);  // version 5
  std::vector<Hypersurfel> got;
  for (const TileKey& k : pinned->tiles.keys()) {
    TileCache::Handle h;
    ASSERT_TRUE(w->read_tile(*pinned, k, &h).is_ok());
    got.insert(got.end(), h.tile().surfels.begin(), h.tile().surfels.end());
  }
  EXPECT_TRUE(got == contents_[4]) << "the pinned version changed under the reader";
  EXPECT_TRUE(all_surfels(*w) == contents_[5]);
}

TEST_F(VersionTest, RevertIsANewVersionThatReadsAsTheOldOneAndCanBeUndone) {
  build();
  {
    auto w = writer();
    ASSERT_TRUE(w->begin_txn("revert", "").is_ok());
    ASSERT_TRUE(w->revert_to(1).is_ok());
    ASSERT_TRUE(w->commit_txn().is_ok());
    EXPECT_EQ(w->version(), 5u);
    EXPECT_TRUE(all_surfels(*w) == contents_[1]);
    EXPECT_EQ(w->frames().size(), 4u) << "frame 4 came with version 3";
    ASSERT_TRUE(w->begin_txn("revert", "").is_ok());
    ASSERT_TRUE(w->revert_to(4).is_ok());
    ASSERT_TRUE(w->commit_txn().is_ok());
  }
  expect_reads_as(at(5).get(), 1, "version 5");
  expect_reads_as(at(6).get(), 4, "version 6 (undo of the revert)");
  expect_reads_as(at(3).get(), 3, "version 3");
  // A revert is refused once the transaction wrote something.
  auto w = writer();
  ASSERT_TRUE(w->begin_txn("edit", "{}").is_ok());
  ASSERT_TRUE(w->replace_tile(TileKey{0, 0, 0, 0}).is_ok());
  EXPECT_TRUE(w->revert_to(2).is_invalid_argument());
}

TEST_F(VersionTest, CompactFreesOnlyWhatDroppedVersionsUsedAndTheRestReadsAsBefore) {
  build();
  const uint64_t before = segment_bytes();
  uint64_t history_bytes = 0;
  {
    std::unique_ptr<Store> r;
    ASSERT_TRUE(Store::open(env_.get(), path_, OpenMode::kReadOnly, 8 << 20, &r).is_ok());
    history_bytes = r->summary().history_bytes;
  }
  EXPECT_GT(history_bytes, 0u)
      << "every tile of frames 0-3 was rewritten: their ingest segments are history";
  CompactReport rep;
  {
    auto w = writer();
    ASSERT_TRUE(w->compact(2, &rep).is_ok());
    EXPECT_EQ(rep.oldest_before, 1u);
    EXPECT_EQ(rep.oldest_after, 3u);
    EXPECT_EQ(rep.segments_removed, 0u)
        << "version 3 still reads every segment versions 1 and 2 used";
    EXPECT_EQ(segment_bytes(), before);
    expect_reads_as(w.get(), 4, "the writer after compact");
  }
  expect_reads_as(at(3).get(), 3, "version 3 after compact");
  expect_reads_as(at(4).get(), 4, "version 4 after compact");
  // A reader keeps only the version it reads (not the oldest's tiles nor the log's block
  // lists: docs/PERFORMANCE.md, "The index's memory"), but still counts the segments
  // the others name: version 3, now the oldest, reads ingest segments version 4 does not.
  {
    auto w = writer();
    std::unique_ptr<Store> r;
    ASSERT_TRUE(Store::open(env_.get(), path_, OpenMode::kReadOnly, 8 << 20, &r).is_ok());
    EXPECT_GT(w->summary().history_bytes, 0u);
    EXPECT_EQ(r->summary().history_bytes, w->summary().history_bytes);
    expect_reads_as(r.get(), 4, "a reader after compact");
  }
  std::unique_ptr<Store> old;
  const Status st = Store::open_version(env_.get(), path_, 2, 8 << 20, &old);
  EXPECT_TRUE(st.is_invalid_argument());
  EXPECT_NE(st.message().find("dropped by hv compact"), std::string::npos) << st.message();
  EXPECT_NE(st.message().find("versions 3 to 4"), std::string::npos) << st.message();
  // Keeping only the latest frees exactly the history bytes: the four ingest segments
  // of frames 0-3, whose every tile a later edit rewrote.
  {
    auto w = writer();
    ASSERT_TRUE(w->compact(1, &rep).is_ok());
    EXPECT_EQ(rep.segments_removed, 4u);
    EXPECT_EQ(rep.bytes_freed, history_bytes);
    EXPECT_EQ(segment_bytes(), before - history_bytes);
    EXPECT_EQ(w->summary().history_bytes, 0u);
  }
  expect_reads_as(at(4).get(), 4, "version 4 after compact to one");
  EXPECT_EQ(at(4)->history().size(), 4u) << "hv log still lists the dropped versions";
  EXPECT_FALSE(at(4)->history()[0].readable);
  EXPECT_TRUE(at(4)->history()[3].readable);
}

// An Env whose segment removals can be switched off: what a compact killed after its
// new manifest, before its removals, leaves behind.
class KeepSegmentsEnv : public FaultInjectionEnv {
 public:
  using FaultInjectionEnv::FaultInjectionEnv;
  bool keep = false;
  Status remove_file(const std::string& path) override {
    if (keep && path.size() > 6 && path.substr(path.size() - 6) == ".hvseg") return Status::ok();
    return FaultInjectionEnv::remove_file(path);
  }
};

TEST_F(VersionTest, ACompactKilledBeforeItsRemovalsIsFinishedByTheNextWriter) {
  build();
  KeepSegmentsEnv env(env_.get());
  const uint64_t before = segment_bytes();
  {
    std::unique_ptr<Store> w;
    ASSERT_TRUE(Store::open(&env, path_, OpenMode::kWriter, 8 << 20, &w).is_ok());
    const uint64_t history = w->summary().history_bytes;
    ASSERT_GT(history, 0u);
    env.keep = true;
    CompactReport rep;
    ASSERT_TRUE(w->compact(1, &rep).is_ok());
    ASSERT_EQ(segment_bytes(), before) << "the removals were meant to be lost";
    env.keep = false;
    // A reader sees only version 4, whatever the folder still holds.
    std::unique_ptr<Store> r;
    EXPECT_TRUE(Store::open_version(&env, path_, 3, 8 << 20, &r).is_invalid_argument());
    w.reset();
    ASSERT_TRUE(Store::open(&env, path_, OpenMode::kWriter, 8 << 20, &w).is_ok());
    EXPECT_EQ(segment_bytes(), before - history) << "the next writer's open finishes the compact";
  }
  expect_reads_as(at(4).get(), 4, "after the finished compact");
}

TEST_F(VersionTest, VersionsThatDoNotExistAreRefusedNamingTheRange) {
  build();
  for (uint64_t n : {uint64_t{0}, uint64_t{5}}) {
    std::unique_ptr<Store> s;
    const Status st = Store::open_version(env_.get(), path_, n, 8 << 20, &s);
    EXPECT_TRUE(st.is_invalid_argument()) << n;
    EXPECT_NE(st.message().find("versions 1 to 4 are readable"), std::string::npos) << st.message();
  }
}

}  // namespace
}  // namespace hv

namespace hv {
namespace {

// apply_edit keeps the tile index in key order in place (appended, merged, removed)
// rather than rebuilt from every tile at each transaction: after any mix of edits it
// holds exactly the tiles a plain map of the same edits holds, in order, each with its
// blocks in (segment, offset) order and their sums.
TEST(ApplyEdit, TheTileIndexStaysTheTilesInKeyOrderThroughEveryKindOfEdit) {
  auto block = [](int x, int t, uint64_t offset) {
    BlockRef b;
    b.key = TileKey{x, 0, 0, t};
    b.segment = 1 + offset % 2;
    b.offset = offset;
    b.size = 10 + static_cast<uint32_t>(offset);
    b.count = 1 + static_cast<uint32_t>(offset % 3);
    const float p[4] = {float(x) + 0.25f * float(offset), 0.5f, -1.0f, float(t)};
    b.bounds.extend(p);
    return b;
  };
  std::map<TileKey, std::vector<BlockRef>> model;  // what the index must hold
  auto apply = [&](const VersionEdit& e, Version* v) {
    if (e.reset) model.clear();
    for (const TileKey& k : e.replaced) model.erase(k);
    for (const BlockRef& b : e.blocks) model[b.key].push_back(b);
    apply_edit(e, v);
  };
  auto check = [&](const Version& v, const char* after) {
    std::vector<TileKey> want;
    for (const auto& [k, blocks] : model) want.push_back(k);
    ASSERT_EQ(v.tiles.keys(), want) << "after " << after;
    for (const auto& [k, blocks] : model) {
      std::vector<BlockRef> sorted = blocks;
      std::sort(sorted.begin(), sorted.end(), [](const BlockRef& a, const BlockRef& b) {
        return a.segment != b.segment ? a.segment < b.segment : a.offset < b.offset;
      });
      const TileMeta* m = v.tile(k);
      ASSERT_NE(m, nullptr) << "after " << after;
      ASSERT_EQ(m->blocks.size(), sorted.size()) << "after " << after;
      uint64_t count = 0, bytes = 0;
      size_t i = 0;
      for (const TileBlock& b : m->blocks) {
        const BlockRef& w = sorted[i++];
        EXPECT_EQ(b.segment, w.segment);
        EXPECT_EQ(b.offset, w.offset);
        EXPECT_EQ(b.size, w.size);
        EXPECT_EQ(b.count, w.count);
        EXPECT_EQ(b.bounds.lo[0], w.bounds.lo[0]);
        EXPECT_EQ(b.bounds.hi[3], w.bounds.hi[3]);
        count += w.count;
        bytes += w.size;
      }
      EXPECT_EQ(m->count, count) << "after " << after;
      EXPECT_EQ(m->bytes, bytes) << "after " << after;
      EXPECT_EQ(m->content, content_hash(m->blocks));
    }
    EXPECT_EQ(v.tile(TileKey{99, 0, 0, 0}), nullptr);
  };
  Version v;
  uint64_t off = 0;
  VersionEdit later;  // tiles after those already there (a writer going on in time)
  for (int x = 0; x < 5; ++x) later.blocks.push_back(block(4 - x, 3, off++));
  apply(later, &v);
  check(v, "the first tiles");
  VersionEdit after;  // appended after the last key
  for (int x = 0; x < 3; ++x) after.blocks.push_back(block(x, 7, off++));
  apply(after, &v);
  check(v, "tiles after them");
  VersionEdit earlier;  // tiles before and among them: merged in
  for (int x = 0; x < 5; ++x) earlier.blocks.push_back(block(x, x % 2 ? 1 : 5, off++));
  earlier.blocks.push_back(block(2, 3, off++));  // a block more for a tile already there
  earlier.blocks.push_back(block(2, 3, 0));      // and one before its others
  apply(earlier, &v);
  check(v, "tiles before and among them");
  VersionEdit rewrite;  // one tile replaced and written again, another replaced and gone
  rewrite.replaced = {TileKey{1, 0, 0, 3}, TileKey{3, 0, 0, 1}};
  rewrite.blocks.push_back(block(1, 3, off++));
  apply(rewrite, &v);
  check(v, "a rewrite");
  EXPECT_EQ(v.tile(TileKey{3, 0, 0, 1}), nullptr);
  EXPECT_EQ(v.tile(TileKey{1, 0, 0, 3})->blocks.size(), 1u);
  VersionEdit reset;
  reset.reset = true;
  reset.blocks.push_back(block(9, 0, off++));
  apply(reset, &v);
  check(v, "a reset");
  EXPECT_EQ(v.tiles.size(), 1u);
}

}  // namespace
}  // namespace hv
