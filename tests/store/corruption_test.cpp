// Flipped and torn bytes on a real disk are found and named (after LevelDB's
// db/corruption_test.cc).
#include <gtest/gtest.h>

#include <fstream>

#include "tests/support/store_builder.h"
#include "tests/support/test_support.h"

namespace hv {
namespace {

using test::small_options;
using test::write_frame;

class CorruptionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::unique_ptr<Store> s;
    ASSERT_TRUE(Store::create(Env::posix(), path_, small_options(), 1 << 20, &s).is_ok());
    ASSERT_TRUE(s->begin_txn("ingest", "{}").is_ok());
    ASSERT_TRUE(write_frame(s.get(), 0, 2, 1).is_ok());
    ASSERT_TRUE(s->commit_txn().is_ok());
  }
  std::string file_named(const std::string& prefix_or_suffix) {
    std::vector<std::string> names;
    EXPECT_TRUE(Env::posix()->list_dir(path_, &names).is_ok());
    for (const std::string& n : names) {
      if (n.find(prefix_or_suffix) != std::string::npos) return path_ + "/" + n;
    }
    return "";
  }
  void flip(const std::string& file, long offset) {
    std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(offset < 0 ? 0 : offset, offset < 0 ? std::ios::end : std::ios::beg);
    if (offset < 0) f.seekg(offset, std::ios::end);
    const std::streampos at = f.tellg();
    char c;
    f.read(&c, 1);
    c ^= 0x5a;
    f.seekp(at);
    f.write(&c, 1);
  }
  test::ScratchDir dir_{"corrupt"};
  const std::string path_ = dir_ / "store";
};

TEST_F(CorruptionTest, FlippedSegmentByteIsCorruptionNamingTheFile) {
  const std::string seg = file_named(".hvseg");
  ASSERT_FALSE(seg.empty());
  flip(seg, 40);
  std::unique_ptr<Store> s;
  ASSERT_TRUE(Store::open(Env::posix(), path_, OpenMode::kReadOnly, 1 << 20, &s).is_ok());
  int corrupt = 0;
  for (const TileKey& k : s->tile_keys()) {
    TileCache::Handle h;
    Status st = s->read_tile(k, &h);
    if (!st.is_ok()) {
      EXPECT_TRUE(st.is_corruption()) << st.to_string();
      EXPECT_NE(st.message().find(".hvseg"), std::string::npos) << st.message();
      ++corrupt;
    }
  }
  EXPECT_EQ(corrupt, 1);
}

TEST_F(CorruptionTest, FlippedManifestRecordIsCorruption) {
  const std::string man = file_named("MANIFEST-");
  flip(man, 20);  // inside the header record, which later records follow
  std::unique_ptr<Store> s;
  Status st = Store::open(Env::posix(), path_, OpenMode::kReadOnly, 1 << 20, &s);
  EXPECT_TRUE(st.is_corruption()) << st.to_string();
  EXPECT_NE(st.message().find("MANIFEST-"), std::string::npos);
}

TEST_F(CorruptionTest, TornManifestTailIsAnUnfinishedCommit) {
  const std::string man = file_named("MANIFEST-");
  std::string data = test::read_text(man);
  ASSERT_GT(data.size(), 30u);
  test::write_text(man, data.substr(0, data.size() - 5));  // the commit record is torn
  std::unique_ptr<Store> s;
  Status st = Store::open(Env::posix(), path_, OpenMode::kReadOnly, 1 << 20, &s);
  ASSERT_TRUE(st.is_ok()) << st.to_string();
  EXPECT_EQ(s->summary().hypersurfels, 0u) << "the torn commit never happened";
  EXPECT_TRUE(s->summary().has_pending);
}

TEST_F(CorruptionTest, CurrentNamingNoManifestIsCorruption) {
  test::write_text(path_ + "/CURRENT", "garbage\n");
  std::unique_ptr<Store> s;
  EXPECT_TRUE(Store::open(Env::posix(), path_, OpenMode::kReadOnly, 1 << 20, &s).is_corruption());
}

}  // namespace
}  // namespace hv
