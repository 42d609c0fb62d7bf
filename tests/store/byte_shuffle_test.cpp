// The tile codec's byte shuffle (store/src/byte_shuffle.h): the SSE2 paths give the bytes
// the format defines (byte b of scalar j at b * count + j), for every width and count,
// and unshuffle inverts shuffle.
#include "store/src/byte_shuffle.h"

#include <gtest/gtest.h>

#include <random>
#include <string>

namespace hv {
namespace {

// The first byte at which a and b differ, or a.size() (the strings are long: printing
// them whole on a failure helps nobody).
size_t first_difference(const std::string& a, const std::string& b) {
  size_t i = 0;
  while (i < a.size() && a[i] == b[i]) ++i;
  return i;
}

template <size_t W>
void check(size_t count, std::mt19937* rng) {
  std::string plain(W * count, '\0');
  for (char& c : plain) c = static_cast<char>((*rng)());
  std::string want(plain.size(), '\0'), got(plain.size(), '\0'), back(plain.size(), '\0');
  for (size_t j = 0; j < count; ++j) {
    for (size_t b = 0; b < W; ++b) want[b * count + j] = plain[W * j + b];
  }
  shuffle<W>(plain.data(), count, got.data());
  ASSERT_EQ(first_difference(got, want), want.size())
      << "shuffle, width " << W << ", count " << count;
  unshuffle<W>(got.data(), count, back.data());
  ASSERT_EQ(first_difference(back, plain), plain.size())
      << "unshuffle, width " << W << ", count " << count;
}

TEST(ByteShuffle, EveryWidthAndCountGivesTheFormatsBytes) {
  std::mt19937 rng(5);
  for (size_t count : {0, 1, 15, 16, 17, 31, 32, 33, 100, 523, 4096, 4099}) {
    check<1>(count, &rng);
    check<2>(count, &rng);
    check<4>(count, &rng);
    check<8>(count, &rng);
  }
}

}  // namespace
}  // namespace hv
