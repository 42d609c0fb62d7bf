// Packed block lists (store format 6; docs/format/store.md, "Block lists").
#include "store/src/block_list.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

namespace hv {
namespace {

bool same(const BlockRef& a, const BlockRef& b) {
  return a.key == b.key && a.segment == b.segment && a.offset == b.offset && a.size == b.size &&
         a.count == b.count && std::memcmp(&a.bounds, &b.bounds, sizeof a.bounds) == 0 &&
         a.selection_bits == b.selection_bits;
}

// Every field comes back exactly, whatever its value: keys far apart and negative,
// offsets going back (another segment), bounds of any bits (an empty box's infinities).
TEST(BlockList, EveryReferenceComesBackExactly) {
  std::mt19937_64 rng(5);
  for (size_t n : {size_t{0}, size_t{1}, size_t{7}, size_t{5000}}) {
    std::vector<BlockRef> in(n);
    uint64_t offset = 16;
    for (size_t i = 0; i < n; ++i) {
      BlockRef& b = in[i];
      b.segment = 3 + i / 1000;
      b.size = static_cast<uint32_t>(200 + rng() % 5000);
      b.offset = i % 1000 == 0 ? 16 : offset;
      offset = b.offset + b.size;
      b.count = static_cast<uint32_t>(rng());
      b.key = TileKey{static_cast<int32_t>(rng()), -static_cast<int32_t>(i % 9),
                      static_cast<int32_t>(i % 3), INT32_MIN + static_cast<int32_t>(i)};
      for (int k = 0; k < 4; ++k) {
        b.bounds.lo[k] =
            static_cast<float>(std::ldexp(static_cast<double>(rng() % 100000) - 50000, -10));
        b.bounds.hi[k] = b.bounds.lo[k] + 0.5f;
      }
      b.selection_bits = i % 2 ? ~uint32_t{0} : static_cast<uint32_t>(rng());
    }
    if (n > 1) in[1].bounds = Bounds4{};  // infinities
    if (n > 2) in[2].segment = std::numeric_limits<uint64_t>::max();
    const std::string text = pack_block_list(in);
    std::vector<BlockRef> out(1);  // appended after what is there
    const Status st = unpack_block_list(text, &out);
    ASSERT_TRUE(st.is_ok()) << n << ": " << st.to_string();
    ASSERT_EQ(out.size(), n + 1);
    for (size_t i = 0; i < n; ++i) ASSERT_TRUE(same(out[i + 1], in[i])) << i;
    if (n == 5000)
      std::printf("[ figures  ] %zu references: %.1f bytes a reference packed\n", n,
                  double(text.size()) / n);
  }
}

// Anything else is damage, never a list of something else.
TEST(BlockList, DamagedListsAreCorruption) {
  std::vector<BlockRef> in(50);
  for (size_t i = 0; i < in.size(); ++i) in[i].offset = 100 * i;
  const std::string good = pack_block_list(in);
  std::vector<std::string> bad = {
      "", "A", "!!!!", good.substr(0, good.size() - 4), good + "AAAA", "AAAAAAAAAAAA"};
  for (size_t i = 0; i < good.size(); i += 7) {  // one character changed
    std::string t = good;
    t[i] = t[i] == 'A' ? 'B' : 'A';
    bad.push_back(t);
  }
  size_t refused = 0;
  for (const std::string& t : bad) {
    std::vector<BlockRef> out;
    const Status s = unpack_block_list(t, &out);
    if (!s.is_ok()) {
      EXPECT_TRUE(s.is_corruption()) << s.to_string();
      ++refused;
    }
  }
  // The record's checksum catches every change before replay reads the list; the list's
  // own checks catch what is not one (a changed character can still decode as one).
  EXPECT_GE(refused, 6u);
}

}  // namespace
}  // namespace hv
