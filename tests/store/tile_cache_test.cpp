#include "store/tile_cache.h"

#include <gtest/gtest.h>

namespace hv {
namespace {

std::shared_ptr<const Tile> make_tile(int x, size_t n) {
  auto t = std::make_shared<Tile>();
  t->key = TileKey{x, 0, 0, 0};
  t->surfels.resize(n);
  return t;
}

TEST(TileCache, EvictsLeastRecentlyUsedByBytes) {
  const size_t one = make_tile(0, 100)->charge();
  TileCache cache(3 * one);
  for (int i = 0; i < 3; ++i) cache.insert(make_tile(i, 100));
  EXPECT_EQ(cache.usage(), 3 * one);
  { auto h = cache.lookup(TileKey{0, 0, 0, 0}); }  // 0 is now most recent
  cache.insert(make_tile(3, 100));                 // evicts 1, the least recent
  EXPECT_TRUE(cache.lookup(TileKey{0, 0, 0, 0}));
  EXPECT_FALSE(cache.lookup(TileKey{1, 0, 0, 0}));
  EXPECT_TRUE(cache.lookup(TileKey{2, 0, 0, 0}));
  EXPECT_TRUE(cache.lookup(TileKey{3, 0, 0, 0}));
  EXPECT_LE(cache.usage(), 3 * one);
}

TEST(TileCache, PinnedEntriesAreNeverEvicted) {
  const size_t one = make_tile(0, 100)->charge();
  TileCache cache(2 * one);
  TileCache::Handle a = cache.insert(make_tile(0, 100));
  TileCache::Handle b = cache.insert(make_tile(1, 100));
  TileCache::Handle c = cache.insert(make_tile(2, 100));  // over capacity, all pinned
  EXPECT_EQ(cache.usage(), 3 * one);
  EXPECT_EQ(cache.pinned_usage(), 3 * one);
  EXPECT_EQ(a.tile().key.x, 0);
  EXPECT_EQ(c.tile().surfels.size(), 100u);
  a.reset();  // unpinning 0 lets it go: usage returns under capacity
  EXPECT_EQ(cache.usage(), 2 * one);
  EXPECT_FALSE(cache.lookup(TileKey{0, 0, 0, 0}));
  EXPECT_TRUE(cache.lookup(TileKey{1, 0, 0, 0}));
}

TEST(TileCache, EraseWhilePinnedKeepsDataUntilRelease) {
  TileCache cache(1 << 20);
  TileCache::Handle h = cache.insert(make_tile(5, 10));
  cache.erase(TileKey{5, 0, 0, 0});
  EXPECT_FALSE(cache.lookup(TileKey{5, 0, 0, 0}));
  EXPECT_EQ(h.tile().surfels.size(), 10u);  // still readable
  h.reset();
  EXPECT_EQ(cache.usage(), 0u);
}

TEST(TileCache, CountsHitsAndMisses) {
  TileCache cache(1 << 20);
  cache.insert(make_tile(1, 1));
  EXPECT_TRUE(cache.lookup(TileKey{1, 0, 0, 0}));
  EXPECT_FALSE(cache.lookup(TileKey{2, 0, 0, 0}));
  EXPECT_EQ(cache.hits(), 1u);
  EXPECT_EQ(cache.misses(), 1u);
}

}  // namespace
}  // namespace hv
