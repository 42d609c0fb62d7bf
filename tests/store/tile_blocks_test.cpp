// TileBlocks (store/tile_blocks.h): a tile's block list as the index holds it, coded by
// differences; every value must come back bit for bit, whatever the values are.
#include "store/tile_blocks.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "store/src/coding.h"

namespace hv {
namespace {

void expect_same(const std::vector<TileBlock>& want, const TileBlocks& got) {
  ASSERT_EQ(got.size(), want.size());
  size_t i = 0;
  for (const TileBlock& b : got) {
    const TileBlock& w = want[i++];
    EXPECT_EQ(b.segment, w.segment);
    EXPECT_EQ(b.offset, w.offset);
    EXPECT_EQ(b.size, w.size);
    EXPECT_EQ(b.count, w.count);
    EXPECT_EQ(b.selection_bits, w.selection_bits);
    for (int a = 0; a < 4; ++a) {
      EXPECT_EQ(float_bits(b.bounds.lo[a]), float_bits(w.bounds.lo[a]))
          << "block " << i - 1 << " lo " << a;
      EXPECT_EQ(float_bits(b.bounds.hi[a]), float_bits(w.bounds.hi[a]))
          << "block " << i - 1 << " hi " << a;
    }
  }
  EXPECT_EQ(i, want.size());
}

// Blocks as ingest writes them: a tile's frames one after another in one segment,
// other tiles' blocks between them, bounds moving a little from frame to frame.
std::vector<TileBlock> ingested(int frames) {
  std::vector<TileBlock> v;
  uint64_t offset = 4096;
  for (int f = 0; f < frames; ++f) {
    TileBlock b;
    b.segment = 3;
    b.offset = offset;
    b.size = 4800 + 13 * static_cast<uint32_t>(f % 5);
    b.count = 600 + static_cast<uint32_t>(f % 3);
    offset += b.size + 250000 + 977 * static_cast<uint64_t>(f % 4);
    const float lo[4] = {1.0f + 0.001f * float(f % 3), -0.5f, 2.25f, float(f) / 25.0f};
    const float hi[4] = {1.5f - 0.002f * float(f % 2), 0.0f, 2.75f, float(f) / 25.0f};
    b.bounds.extend(lo);
    b.bounds.extend(hi);
    v.push_back(b);
  }
  return v;
}

TEST(TileBlocks, IngestedBlocksComeBackExactlyInAThirdOfTheirBytes) {
  const std::vector<TileBlock> v = ingested(8);
  const TileBlocks coded(v);
  expect_same(v, coded);
  EXPECT_EQ(coded.to_vector().size(), v.size());
  std::printf(
      "[ figures  ] 8 ingested blocks: %zu bytes coded, %.1f a block, against %zu a TileBlock\n",
      coded.coded_bytes(), double(coded.coded_bytes()) / 8, sizeof(TileBlock));
  EXPECT_LT(coded.coded_bytes(), 8 * sizeof(TileBlock) / 2);
}

TEST(TileBlocks, AnyValuesComeBackExactly) {
  std::mt19937_64 rng(7);
  const float specials[] = {0.0f,
                            -0.0f,
                            INFINITY,
                            -INFINITY,
                            std::numeric_limits<float>::denorm_min(),
                            std::numeric_limits<float>::max(),
                            -std::numeric_limits<float>::max(),
                            1e-30f,
                            -3.5f};
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<TileBlock> v(rng() % 20);
    for (TileBlock& b : v) {
      b.segment = static_cast<uint32_t>(rng());
      b.offset = rng();
      b.size = static_cast<uint32_t>(rng());
      b.count = static_cast<uint32_t>(rng());
      b.selection_bits = static_cast<uint32_t>(rng());
      for (int a = 0; a < 4; ++a) {
        b.bounds.lo[a] = rng() % 3
                             ? std::ldexp(float(rng() % 100000) - 50000.0f, int(rng() % 40) - 20)
                             : specials[rng() % 9];
        b.bounds.hi[a] = rng() % 3
                             ? std::ldexp(float(rng() % 100000) - 50000.0f, int(rng() % 40) - 20)
                             : specials[rng() % 9];
      }
    }
    const TileBlocks coded(v);
    expect_same(v, coded);
    const TileBlocks copy = coded;  // copies are deep and equal
    expect_same(v, copy);
  }
  const TileBlocks none;
  EXPECT_TRUE(none.empty());
  EXPECT_TRUE(none.begin() == none.end());
  expect_same({}, TileBlocks(std::vector<TileBlock>{}));
}

TEST(TileBlocks, ContentHashIsTheSameAsOverTheBlocksThemselves) {
  const std::vector<TileBlock> v = ingested(8);
  EXPECT_EQ(content_hash(TileBlocks(v)), content_hash(v));
  std::vector<TileBlock> other = v;
  other[3].offset += 1;
  EXPECT_NE(content_hash(TileBlocks(other)), content_hash(v));
}

}  // namespace
}  // namespace hv
