// Damage to a store's files is reported as damage, never read as something else, and
// never lets a writer remove data (issue 8; LevelDB's log_test / SQLite's journal tests).
//
// One store is written through every kind of manifest record (header, txn_begin,
// checkpoint with blocks / frames / replaced tiles / selections, txn_commit, txn_abort,
// a pending transaction), one record per call, and the writer's own view of the store
// is taken after each: that is the oracle. Then, for every record: flip bits of its
// length, checksum, type and payload; truncate at every record boundary and inside each
// record; fill the tail with zeros. Opening must either give exactly the oracle state of
// an earlier boundary (only for a torn tail) or fail with Corruption naming the manifest
// and the offset; a writer's open of a damaged store must change no file, and no open
// may ever remove a segment. The same for CURRENT and for segments.
#include <gtest/gtest.h>

#include <map>
#include <sstream>

#include "store/check.h"
#include "store/src/manifest_log.h"
#include "tests/support/store_builder.h"

namespace hv {
namespace {

using test::all_surfels;
using test::small_options;
using test::write_frame;

using Files = std::map<std::string, std::string>;

// Everything a reader can observe: visible samples, frames, selections, pending work.
std::string state_of(const Store& s) {
  uint64_t h = 1469598103934665603ull;
  const std::vector<Hypersurfel> all = all_surfels(s);
  const auto* b = reinterpret_cast<const unsigned char*>(all.data());
  for (size_t i = 0; i < all.size() * sizeof(Hypersurfel); ++i) h = (h ^ b[i]) * 1099511628211ull;
  const StoreSummary sum = s.summary();
  std::ostringstream o;
  o << std::hex << h << std::dec << " n=" << all.size() << " frames=";
  for (int32_t f : sum.frames) o << f << ",";
  o << " sel=";
  for (const auto& [name, info] : sum.selections)
    o << name << ":" << info.bit << ":" << info.count << ",";
  if (sum.has_pending) {
    o << " pending=" << sum.pending.kind << ":" << sum.pending.blocks << ":";
    for (int32_t f : sum.pending.frames_done) o << f << ",";
  }
  return o.str();
}

class ManifestDamageTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::unique_ptr<Store> s;
    ASSERT_TRUE(Store::create(env_.get(), path_, small_options(), 8 << 20, &s).is_ok());
    manifest_ = s->manifest_file();
    boundaries_.push_back(0);  // an empty manifest: not a store
    states_.push_back("");
    mark(*s);
    auto step = [&](const Status& st) {
      ASSERT_TRUE(st.is_ok()) << st.to_string();
      mark(*s);
    };
    step(s->begin_txn("ingest", "{\"capture\":\"x\"}"));
    step(write_frame(s.get(), 0, 2, 1));
    step(write_frame(s.get(), 1, 2, 2));
    step(write_frame(s.get(), 4, 2, 3));
    step(s->commit_txn());
    step(s->begin_txn("select", "{}"));
    {  // an edit: tile (0,0,0,0) rewritten, a selection recorded, in one checkpoint
      const Grid& g = s->options().grid;
      const TileKey key{0, 0, 0, 0};
      auto surfels = test::random_surfels(g, key, 150, 77);
      for (Hypersurfel& h : surfels) h.t = 0;
      ASSERT_TRUE(s->replace_tile(key).is_ok());
      ASSERT_TRUE(s->append_block(encode_tile_block(g, s->options().codec, 3, key, surfels.data(),
                                                    surfels.size()))
                      .is_ok());
      ASSERT_TRUE(s->set_selections({{"figure", SelectionInfo{0, 150}}}).is_ok());
      step(s->checkpoint({}, "{}"));
    }
    step(s->commit_txn());
    step(s->begin_txn("ingest", "{}"));
    step(s->abort_txn());
    step(s->begin_txn("ingest", "{\"capture\":\"y\"}"));
    step(write_frame(s.get(), 5, 2, 4));  // left pending
    s.reset();
    ASSERT_TRUE(env_->read_file(manifest_, &good_).is_ok());
    ASSERT_TRUE(scan_manifest(manifest_, good_, &scan_).is_ok());
    ASSERT_EQ(scan_.records.size() + 1, boundaries_.size())
        << "each step above appends exactly one record";
    for (size_t i = 0; i < scan_.records.size(); ++i)
      ASSERT_EQ(scan_.records[i].offset, boundaries_[i]);
    files_ = snapshot();
  }

  void mark(const Store& s) {
    uint64_t size = 0;
    ASSERT_TRUE(env_->file_size(s.manifest_file(), &size).is_ok());
    boundaries_.push_back(size);
    states_.push_back(state_of(s));
  }

  Files snapshot() {
    Files f;
    std::vector<std::string> names;
    EXPECT_TRUE(env_->list_dir(path_, &names).is_ok());
    for (const std::string& n : names) EXPECT_TRUE(env_->read_file(path_ + "/" + n, &f[n]).is_ok());
    return f;
  }
  void restore(const Files& f) {
    std::vector<std::string> names;
    ASSERT_TRUE(env_->list_dir(path_, &names).is_ok());
    for (const std::string& n : names) ASSERT_TRUE(env_->remove_file(path_ + "/" + n).is_ok());
    for (const auto& [n, data] : f) put(path_ + "/" + n, data);
  }
  void put(const std::string& file, const std::string& data) {
    std::unique_ptr<WritableFile> w;
    ASSERT_TRUE(env_->new_writable_file(file, false, &w).is_ok());
    ASSERT_TRUE(w->append(data).is_ok());
    ASSERT_TRUE(w->close().is_ok());
  }
  static std::vector<std::string> segments(const Files& f) {
    std::vector<std::string> out;
    for (const auto& [n, d] : f) {
      if (n.size() > 6 && n.compare(n.size() - 6, 6, ".hvseg") == 0) out.push_back(n);
    }
    return out;
  }

  // The store as it is now reads as state `want` (read-only and after a writer's open),
  // and no open removed a segment.
  void expect_reads_as(const std::string& want, const std::string& what) {
    const Files before = snapshot();
    std::unique_ptr<Store> r;
    Status st = Store::open(env_.get(), path_, OpenMode::kReadOnly, 8 << 20, &r);
    ASSERT_TRUE(st.is_ok()) << what << ": " << st.to_string();
    EXPECT_EQ(state_of(*r), want) << what;
    r.reset();
    std::unique_ptr<Store> w;
    st = Store::open(env_.get(), path_, OpenMode::kWriter, 8 << 20, &w);
    ASSERT_TRUE(st.is_ok()) << what << ": " << st.to_string();
    EXPECT_EQ(state_of(*w), want) << what << " (writer)";
    w.reset();
    EXPECT_EQ(segments(snapshot()), segments(before)) << what << ": an open removed a segment";
    ++torn_;
  }

  // Opening fails with Corruption naming `file` (and an offset when `offset`), and a
  // writer's attempt changes no file at all.
  void expect_damaged(const std::string& file, bool offset, const std::string& what) {
    const Files before = snapshot();
    for (OpenMode mode : {OpenMode::kReadOnly, OpenMode::kWriter}) {
      std::unique_ptr<Store> s;
      Status st = Store::open(env_.get(), path_, mode, 8 << 20, &s);
      ASSERT_TRUE(st.is_corruption())
          << what << ": " << (st.is_ok() ? "opened as " + state_of(*s) : st.to_string());
      EXPECT_NE(st.message().find(file), std::string::npos) << what << ": " << st.message();
      if (offset) {
        EXPECT_NE(st.message().find("offset"), std::string::npos) << what << ": " << st.message();
      }
    }
    EXPECT_EQ(snapshot(), before) << what << ": a refused writer changed the store's files";
    ++damaged_;
  }

  std::unique_ptr<Env> env_ = new_mem_env();
  const std::string path_ = "/store";
  std::string manifest_, good_;
  ManifestScan scan_;
  std::vector<uint64_t> boundaries_;
  std::vector<std::string> states_;
  Files files_;
  int torn_ = 0, damaged_ = 0;
};

TEST_F(ManifestDamageTest, EveryFlippedBitOfEveryRecordIsReportedAsDamage) {
  const std::string mname = manifest_.substr(manifest_.find_last_of('/') + 1);
  for (size_t r = 0; r < scan_.records.size(); ++r) {
    const size_t at = scan_.records[r].offset;
    const size_t len = scan_.records[r].payload.size();
    std::vector<std::pair<size_t, int>> flips = {
        {at + 0, 0},          {at + 0, 3},           {at + 1, 7},
        {at + 2, 1},          {at + 3, 6},           {at + 3, 0},  // length
        {at + 4, 0},          {at + 5, 4},           {at + 7, 7},  // CRC
        {at + 8, 0},          {at + 8 + len / 2, 2}, {at + 8 + len - 1, 0},
        {at + 8 + len - 1, 6}};  // payload
    const size_t type = good_.find("\"type\":\"", at + 8);
    ASSERT_LT(type, at + 8 + len);
    flips.push_back({type + 8, 0});  // the type's first letter
    flips.push_back({type + 8, 5});  // its case
    for (const auto& [byte, bit] : flips) {
      std::string bad = good_;
      bad[byte] = static_cast<char>(bad[byte] ^ (1 << bit));
      restore(files_);
      put(manifest_, bad);
      expect_damaged(mname, true,
                     "record " + std::to_string(r) + ", byte " + std::to_string(byte) + " bit " +
                         std::to_string(bit));
    }
  }
  EXPECT_EQ(damaged_, static_cast<int>(scan_.records.size()) * 15);
}

// The records kept by a cut at boundary k are 0..k-1. A transaction whose begin record is
// not among them but whose sealed segment is on disk was lost, not torn: a crash cannot
// lose a begin record that is already durable. The first boundary that keeps every
// segment-writing transaction's begin is the first that reads as a torn tail.
size_t first_boundary_keeping_every_begin(const Files& files, const ManifestScan& scan) {
  std::map<uint64_t, size_t> begin_at;  // txn -> record index
  for (size_t i = 0; i < scan.records.size(); ++i) {
    const std::string p(scan.records[i].payload);
    if (p.find("\"txn_begin\"") == std::string::npos) continue;
    const size_t t = p.find("\"txn\":");
    begin_at[std::stoull(p.substr(t + 6))] = i;
  }
  size_t need = 0;
  for (const auto& [name, data] : files) {
    if (name.size() < 6 || name.compare(name.size() - 6, 6, ".hvseg") != 0 || data.size() < 32)
      continue;
    EXPECT_EQ(data.substr(0, 8), "HVSEG003") << name;
    uint64_t txn = 0;
    for (int i = 0; i < 8; ++i)
      txn |= uint64_t{static_cast<unsigned char>(data[24 + i])} << (8 * i);
    EXPECT_TRUE(begin_at.count(txn)) << name << " of transaction " << txn;
    need = std::max(need, begin_at[txn] + 1);
  }
  return need;
}

TEST_F(ManifestDamageTest, TruncationIsATornTailThatReadsAsTheStateBeforeIt) {
  const std::string mname = manifest_.substr(manifest_.find_last_of('/') + 1);
  // Before `keep_all`, a cut loses a transaction whose segment is there: damage.
  const size_t keep_all = first_boundary_keeping_every_begin(files_, scan_);
  ASSERT_EQ(keep_all, scan_.records.size() - 1)
      << "the pending ingest's begin is the last segment writer's";
  int lost = 0;
  for (size_t r = 0; r < scan_.records.size(); ++r) {
    const size_t at = boundaries_[r], end = boundaries_[r + 1];
    const size_t len = end - at - 8;
    // At the record's end, and inside it: in the header, at the payload's start, middle, end.
    std::vector<std::pair<size_t, size_t>> cuts = {{end, r + 1}};  // {size, boundary it reads as}
    for (size_t in :
         {size_t{1}, size_t{4}, size_t{7}, size_t{8}, size_t{9}, 8 + len / 2, 8 + len - 1}) {
      cuts.push_back({at + in, r});
    }
    for (const auto& [size, boundary] : cuts) {
      restore(files_);
      put(manifest_, good_.substr(0, size));
      const std::string what =
          "cut at " + std::to_string(size) + " (record " + std::to_string(r) + ")";
      if (boundary == 0) {
        expect_damaged(mname, false, what);  // not even the header survived
      } else if (boundary < keep_all) {
        expect_damaged("lost commits", false, what);  // whole records gone, their segments say so
        ++lost;
      } else {
        expect_reads_as(states_[boundary], what);
      }
    }
  }
  EXPECT_GT(lost, 70);
  // Zeros where the file grew but its data never came: at the end, and over the last payload.
  restore(files_);
  put(manifest_, good_ + std::string(100, '\0'));
  expect_reads_as(states_.back(), "zero-filled tail");
  restore(files_);
  std::string zeroed = good_;
  std::fill(zeroed.end() - 10, zeroed.end(), '\0');
  put(manifest_, zeroed);
  expect_reads_as(states_[states_.size() - 2], "zeros over the last record's end");
  EXPECT_GE(torn_, 1 + 8 + 2)
      << "the cut after the last begin, those in the last record, and the zeros";
}

TEST_F(ManifestDamageTest, ATruncatedManifestLosesNoSegmentEvenAfterTheWriterMovesOn) {
  // A copy cut at a record boundary that lost whole transactions is damage (their
  // segments name transactions the manifest never saw begin): check fails, writers
  // refuse. Repair keeps the manifest's state and names those segments orphans; then the
  // store opens, later writers move on, and no open removes any segment (hv check lists
  // each unreferenced one).
  restore(files_);
  put(manifest_, good_.substr(0, boundaries_[2]));  // header + the first txn_begin
  const auto segs = segments(snapshot());
  ASSERT_FALSE(segs.empty());
  expect_damaged("lost commits", false, "cut after the first begin");
  CheckReport rep;
  ASSERT_TRUE(check_store(env_.get(), path_, &rep).is_ok());
  EXPECT_FALSE(rep.ok());
  RepairReport repair;
  ASSERT_TRUE(Store::repair(env_.get(), path_, &repair).is_ok());
  EXPECT_EQ(repair.dropped.size(), 2u)
      << "the select's and the pending ingest's segments (txns 2 and 4)";
  for (int i = 0; i < 2; ++i) {
    std::unique_ptr<Store> w;
    ASSERT_TRUE(Store::open(env_.get(), path_, OpenMode::kWriter, 8 << 20, &w).is_ok());
  }
  EXPECT_EQ(segments(snapshot()), segs);
  ASSERT_TRUE(check_store(env_.get(), path_, &rep).is_ok());
  EXPECT_TRUE(rep.ok()) << rep.to_json();
  EXPECT_EQ(rep.notes.size(), segs.size()) << "each unreferenced segment is listed";
}

TEST_F(ManifestDamageTest, EveryFlipAndCutOfCurrentIsDamageOrTheSameStore) {
  std::string current;
  ASSERT_TRUE(env_->read_file(path_ + "/CURRENT", &current).is_ok());
  int same = 0, damaged = 0;
  auto try_current = [&](const std::string& text, const std::string& what) {
    restore(files_);
    put(path_ + "/CURRENT", text);
    std::unique_ptr<Store> s;
    Status st = Store::open(env_.get(), path_, OpenMode::kReadOnly, 8 << 20, &s);
    if (st.is_ok()) {
      EXPECT_EQ(state_of(*s), states_.back()) << what << ": opened as another store";
      ++same;
    } else {
      EXPECT_TRUE(st.is_corruption()) << what << ": " << st.to_string();
      EXPECT_NE(st.message().find("CURRENT"), std::string::npos) << what << ": " << st.message();
      ++damaged;
    }
  };
  for (size_t i = 0; i < current.size(); ++i) {
    for (int bit = 0; bit < 8; ++bit) {
      std::string bad = current;
      bad[i] = static_cast<char>(bad[i] ^ (1 << bit));
      try_current(bad, "CURRENT byte " + std::to_string(i) + " bit " + std::to_string(bit));
    }
  }
  for (size_t n = 0; n < current.size(); ++n)
    try_current(current.substr(0, n), "CURRENT cut at " + std::to_string(n));
  EXPECT_GT(damaged, 8 * static_cast<int>(current.size()));
  EXPECT_GE(same, 1) << "the line without its checksum (an older store's CURRENT) still reads";

  // No CURRENT at all: the folder's store files make it a damaged store, not a new one.
  restore(files_);
  ASSERT_TRUE(env_->remove_file(path_ + "/CURRENT").is_ok());
  const Files before = snapshot();
  std::unique_ptr<Store> s;
  EXPECT_TRUE(Store::open(env_.get(), path_, OpenMode::kReadOnly, 1 << 20, &s).is_corruption());
  Status st = Store::create(env_.get(), path_, small_options(), 1 << 20, &s);
  EXPECT_TRUE(st.is_corruption()) << st.to_string();
  EXPECT_EQ(snapshot(), before) << "create over a store without CURRENT must not touch it";
}

TEST_F(ManifestDamageTest, DamagedSegmentsAreFoundByReadsAndByCheck) {
  const auto segs = segments(files_);
  ASSERT_GE(segs.size(), 3u);
  CheckReport rep;
  restore(files_);
  ASSERT_TRUE(check_store(env_.get(), path_, &rep).is_ok());
  ASSERT_TRUE(rep.ok()) << rep.to_json();
  EXPECT_GT(rep.blocks_checked, 6u);
  const uint64_t samples = rep.samples_checked;

  std::map<std::string, size_t> live_block;  // a segment -> the middle of a block a version names
  {
    std::unique_ptr<Store> s;
    ASSERT_TRUE(Store::open(env_.get(), path_, OpenMode::kReadOnly, 8 << 20, &s).is_ok());
    std::vector<BlockRef> blocks = s->pending_blocks();
    for (const TileKey& k : s->tile_keys()) {
      for (const TileBlock& b : s->tile_meta(k)->blocks) blocks.push_back(b.ref(k));
    }
    for (const BlockRef& b : blocks) {
      const std::string name = s->segment_path(b.segment).substr(path_.size() + 1);
      live_block[name] = b.offset + b.size / 2;
    }
  }
  for (const std::string& seg : segs) {
    const std::string& data = files_.at(seg);
    ASSERT_TRUE(live_block.count(seg)) << seg;
    struct Case {
      std::string what, bytes;
      bool remove;
    };
    std::vector<Case> cases;
    for (size_t at : {size_t{3}, size_t{12}, live_block[seg], data.size() - 20}) {
      std::string bad = data;
      bad[at] = static_cast<char>(bad[at] ^ 0x10);
      cases.push_back({"flip at " + std::to_string(at), bad, false});
    }
    cases.push_back({"truncated to half", data.substr(0, data.size() / 2), false});
    cases.push_back({"missing", "", true});
    for (const Case& c : cases) {
      restore(files_);
      if (c.remove) {
        ASSERT_TRUE(env_->remove_file(path_ + "/" + seg).is_ok());
      } else {
        put(path_ + "/" + seg, c.bytes);
      }
      ASSERT_TRUE(check_store(env_.get(), path_, &rep).is_ok());
      // A flip inside the seal (the last 16 bytes) or the store id is found only by check's
      // header read; every other flip, a cut and a missing file, by reading the blocks.
      EXPECT_FALSE(rep.ok()) << seg << " " << c.what;
      for (const std::string& p : rep.problems) {
        EXPECT_NE(p.find(seg), std::string::npos) << seg << " " << c.what << ": " << p;
      }
      // Reading the store's tiles meets the same damage as Corruption, never as an I/O error.
      std::unique_ptr<Store> s;
      ASSERT_TRUE(Store::open(env_.get(), path_, OpenMode::kReadOnly, 8 << 20, &s).is_ok());
      for (const TileKey& k : s->tile_keys()) {
        TileCache::Handle h;
        Status st = s->read_tile(k, &h);
        if (!st.is_ok()) {
          EXPECT_TRUE(st.is_corruption()) << seg << " " << c.what << ": " << st.to_string();
        }
      }
    }
  }
  EXPECT_GT(samples, 0u);
}

TEST_F(ManifestDamageTest, RepairKeepsEveryIntactTransactionAndRemovesNothing) {
  auto flip = [&](size_t record, size_t into) {
    restore(files_);
    std::string bad = good_;
    bad[scan_.records[record].offset + into] ^= 0x04;
    put(manifest_, bad);
  };
  auto repaired_state = [&](RepairReport* rep) {
    const auto segs = segments(snapshot());
    Status st = Store::repair(env_.get(), path_, rep);
    EXPECT_TRUE(st.is_ok()) << st.to_string();
    EXPECT_EQ(segments(snapshot()), segs) << "repair removed a segment";
    std::unique_ptr<Store> s;
    st = Store::open(env_.get(), path_, OpenMode::kReadOnly, 8 << 20, &s);
    EXPECT_TRUE(st.is_ok()) << st.to_string();
    return st.is_ok() ? state_of(*s) : st.to_string();
  };
  RepairReport rep;
  // Damage in the pending transaction's checkpoint (the last record): that transaction
  // goes, everything committed before it stays.
  flip(scan_.records.size() - 1, 20);
  EXPECT_EQ(repaired_state(&rep), states_[scan_.records.size() - 2]) << "as before txn 4 began";
  ASSERT_EQ(rep.dropped.size(), 1u);
  EXPECT_NE(rep.dropped[0].find("transaction 4"), std::string::npos) << rep.dropped[0];
  EXPECT_FALSE(rep.damage.empty());

  // Damage in the first ingest's second checkpoint: that transaction goes, and so does
  // everything after it, which read the store it left: the edit (it rewrote tile 0 from
  // the ingest's samples) and the pending ingest. What stays is a prefix of the history.
  flip(3, 30);
  repaired_state(&rep);
  ASSERT_EQ(rep.dropped.size(), 3u);
  EXPECT_NE(rep.dropped[0].find("transaction 1 ('ingest'"), std::string::npos) << rep.dropped[0];
  EXPECT_NE(rep.dropped[1].find("transaction 2 ('select'"), std::string::npos) << rep.dropped[1];
  EXPECT_NE(rep.dropped[1].find("committed after transaction 1, which was dropped"),
            std::string::npos)
      << rep.dropped[1];
  EXPECT_NE(rep.dropped[2].find("transaction 4 ('ingest'"), std::string::npos) << rep.dropped[2];
  std::unique_ptr<Store> s;
  ASSERT_TRUE(Store::open(env_.get(), path_, OpenMode::kReadOnly, 8 << 20, &s).is_ok());
  EXPECT_EQ(s->summary().hypersurfels, 0u) << "nothing built on the dropped ingest stays";
  EXPECT_EQ(s->summary().selections.count("figure"), 0u);
  EXPECT_FALSE(s->summary().has_pending);
  EXPECT_EQ(s->version(), 0u);
  s.reset();
  CheckReport check;
  ASSERT_TRUE(check_store(env_.get(), path_, &check).is_ok());
  EXPECT_TRUE(check.ok()) << check.to_json();

  // Without CURRENT, the newest manifest is repaired: here, all of it.
  restore(files_);
  ASSERT_TRUE(env_->remove_file(path_ + "/CURRENT").is_ok());
  EXPECT_EQ(repaired_state(&rep), states_.back());

  // No header: nothing can be salvaged, and nothing is touched.
  flip(0, 10);
  const Files before = snapshot();
  EXPECT_TRUE(Store::repair(env_.get(), path_, &rep).is_corruption());
  EXPECT_EQ(snapshot(), before);
}

}  // namespace
}  // namespace hv

namespace hv {
namespace {

// Found by the manifest harness (tests/fuzz/corpus/manifest/regression-number-out-of-range):
// a record whose JSON holds a number no double holds threw out of the torn-tail check and
// aborted the process. Such text is damage, never a torn prefix.
TEST(ManifestLog, ANumberOutOfRangeIsDamageNotACrash) {
  EXPECT_FALSE(is_json_prefix("{\"v\": 6E666"));
  EXPECT_FALSE(is_json_prefix("[1E400, 2]"));
  EXPECT_TRUE(is_json_prefix("{\"v\": 6"));
  EXPECT_FALSE(is_json_prefix("{\"v\": 6}"));
}

}  // namespace
}  // namespace hv

namespace hv {
namespace {

// Reads of a manifest give, once, the bytes it had before (a reader whose replay raced
// a writer that then began a transaction and sealed its first segment).
class StaleOnceEnv : public Env {
 public:
  StaleOnceEnv(Env* base, std::string file, std::string stale)
      : base_(base), file_(std::move(file)), stale_(std::move(stale)) {}
  Status new_writable_file(const std::string& p, bool a,
                           std::unique_ptr<WritableFile>* o) override {
    return base_->new_writable_file(p, a, o);
  }
  Status new_random_access_file(const std::string& p,
                                std::unique_ptr<RandomAccessFile>* o) override {
    return base_->new_random_access_file(p, o);
  }
  Status read_file(const std::string& p, std::string* out) override {
    if (p == file_ && !used_) {
      used_ = true;
      *out = stale_;
      return Status::ok();
    }
    return base_->read_file(p, out);
  }
  bool file_exists(const std::string& p) override { return base_->file_exists(p); }
  Status file_size(const std::string& p, uint64_t* s) override { return base_->file_size(p, s); }
  Status list_dir(const std::string& p, std::vector<std::string>* n) override {
    return base_->list_dir(p, n);
  }
  Status create_dirs(const std::string& p) override { return base_->create_dirs(p); }
  Status remove_file(const std::string& p) override { return base_->remove_file(p); }
  Status rename_file(const std::string& a, const std::string& b) override {
    return base_->rename_file(a, b);
  }
  Status sync_file(const std::string& p) override { return base_->sync_file(p); }
  Status sync_dir(const std::string& p) override { return base_->sync_dir(p); }
  Status lock_file(const std::string& p, std::unique_ptr<FileLock>* l) override {
    return base_->lock_file(p, l);
  }

 private:
  Env* base_;
  std::string file_, stale_;
  bool used_ = false;
};

// A reader that replayed the manifest just before a writer began a transaction and
// sealed its first segment sees a sealed segment of a transaction its replay did not
// know: the live manifest, read again, names it, so the store opens (as it was when
// replayed), and it is not called damaged. A cut manifest that lost it still is.
TEST(LostCommits, ASegmentOfAWriterWorkingBesideTheOpenIsNotLostCommits) {
  std::unique_ptr<Env> mem = new_mem_env();
  std::unique_ptr<Store> w;
  ASSERT_TRUE(Store::create(mem.get(), "/s", test::small_options(), 8 << 20, &w).is_ok());
  ASSERT_TRUE(w->begin_txn("ingest", "{}").is_ok());
  ASSERT_TRUE(test::write_frame(w.get(), 0, 2, 1).is_ok());
  ASSERT_TRUE(w->commit_txn().is_ok());
  const std::string manifest = w->manifest_file();
  std::string before;
  ASSERT_TRUE(mem->read_file(manifest, &before).is_ok());
  // The writer goes on: a new transaction with a sealed segment, not committed yet.
  ASSERT_TRUE(w->begin_txn("ingest", "{}").is_ok());
  ASSERT_TRUE(test::write_frame(w.get(), 1, 2, 2).is_ok());
  StaleOnceEnv racing(mem.get(), manifest, before);
  std::unique_ptr<Store> r;
  const Status s = Store::open(&racing, "/s", OpenMode::kReadOnly, 8 << 20, &r);
  ASSERT_TRUE(s.is_ok()) << s.to_string();
  EXPECT_EQ(r->summary().frames, (std::set<int32_t>{0}));
  // The same bytes as the store's own manifest, with no writer to name the transaction:
  // lost commits.
  w.reset();
  std::unique_ptr<WritableFile> f;
  ASSERT_TRUE(mem->new_writable_file(manifest, false, &f).is_ok());
  ASSERT_TRUE(f->append(before).is_ok());
  ASSERT_TRUE(f->close().is_ok());
  const Status cut = Store::open(mem.get(), "/s", OpenMode::kReadOnly, 8 << 20, &r);
  EXPECT_TRUE(cut.is_corruption()) << cut.to_string();
  EXPECT_NE(cut.message().find("lost commits"), std::string::npos) << cut.message();
}

}  // namespace
}  // namespace hv
