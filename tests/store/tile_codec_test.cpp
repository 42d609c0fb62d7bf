#include "store/tile_codec.h"

#include <gtest/gtest.h>

#include <zlib.h>

#include <cmath>
#include <cstring>

#include "tests/support/surfels.h"

namespace hv {
namespace {

Grid test_grid() {
  Grid g;
  g.cell_size = 0.5;
  g.cell_frames = 8;
  g.fps = 25;
  return g;
}

TEST(TileCodec, LosslessRoundTripIsBitExact) {
  const Grid g = test_grid();
  const TileKey key{-3, 0, 7, 2};
  for (size_t n : {size_t{0}, size_t{1}, size_t{17}, size_t{5000}}) {
    const auto in = test::random_surfels(g, key, n, 42 + static_cast<uint32_t>(n));
    const EncodedBlock b = encode_tile_block(g, TileCodec::kZstd, 3, key, in.data(), in.size());
    EXPECT_EQ(b.count, n);
    std::vector<Hypersurfel> out;
    ASSERT_TRUE(decode_tile_block(b.bytes, g, key, "test", &out).is_ok());
    ASSERT_EQ(out.size(), n);
    for (size_t i = 0; i < n; ++i) ASSERT_EQ(out[i], in[i]) << i << ": " << out[i].to_string();
  }
}

TEST(TileCodec, Q16PositionsWithinStatedErrorOtherAttributesExact) {
  const Grid g = test_grid();
  const TileKey key{1, -2, 3, 0};
  const auto in = test::random_surfels(g, key, 4000, 7);
  const EncodedBlock b = encode_tile_block(g, TileCodec::kZstdQ16, 3, key, in.data(), in.size());
  std::vector<Hypersurfel> out;
  ASSERT_TRUE(decode_tile_block(b.bytes, g, key, "test", &out).is_ok());
  const double bound = codec_position_error(g, TileCodec::kZstdQ16) + 1e-6;  // + float rounding
  EXPECT_NEAR(codec_position_error(g, TileCodec::kZstdQ16), 0.5 * 0.5 / 65535, 1e-12);
  double worst = 0;
  for (size_t i = 0; i < in.size(); ++i) {
    for (int a = 0; a < 3; ++a) worst = std::max(worst, std::abs(double(out[i].position[a]) - in[i].position[a]));
    Hypersurfel x = out[i];
    std::copy(in[i].position, in[i].position + 3, x.position);
    ASSERT_EQ(x, in[i]) << "only positions may change";
  }
  EXPECT_LE(worst, bound);
  EXPECT_GT(worst, 0.0) << "q16 should actually quantise";
}

TEST(TileCodec, EveryFlippedByteIsDetected) {
  const Grid g = test_grid();
  const TileKey key{0, 0, 0, 0};
  const auto in = test::random_surfels(g, key, 300, 3);
  const EncodedBlock b = encode_tile_block(g, TileCodec::kZstd, 3, key, in.data(), in.size());
  for (size_t pos = 0; pos < b.bytes.size(); pos += 7) {
    std::string bad = b.bytes;
    bad[pos] = static_cast<char>(bad[pos] ^ 0x20);
    std::vector<Hypersurfel> out;
    Status s = decode_tile_block(bad, g, key, "seg@0", &out);
    ASSERT_TRUE(s.is_corruption()) << "flip at " << pos << " not detected";
    EXPECT_NE(s.message().find("seg@0"), std::string::npos) << s.message();
  }
}

TEST(TileCodec, WrongKeyAndTruncationAreCorruption) {
  const Grid g = test_grid();
  const TileKey key{0, 1, 0, 0};
  const auto in = test::random_surfels(g, key, 50, 4);
  const EncodedBlock b = encode_tile_block(g, TileCodec::kZstd, 3, key, in.data(), in.size());
  std::vector<Hypersurfel> out;
  EXPECT_TRUE(decode_tile_block(b.bytes, g, TileKey{0, 2, 0, 0}, "x", &out).is_corruption());
  EXPECT_TRUE(decode_tile_block(b.bytes.substr(0, b.bytes.size() / 2), g, key, "x", &out).is_corruption());
  EXPECT_TRUE(decode_tile_block("", g, key, "x", &out).is_corruption());
}

// Found by hv_fuzz_tile (libFuzzer): a block whose checksum is right but whose count
// claims 2^32 - 16 surfels made the decoder allocate ~275 GB before reading a column.
// The directory is now checked against what its payloads can hold first.
TEST(TileCodec, AHugeSurfelCountWithAValidChecksumIsCorruptionNotAnAllocation) {
  const Grid g = test_grid();
  const TileKey key{0, 0, 0, 0};
  const auto in = test::random_surfels(g, key, 40, 5);
  const EncodedBlock b = encode_tile_block(g, TileCodec::kZstd, 3, key, in.data(), in.size());
  std::string bad = b.bytes;
  const uint32_t n = 0xFFFFFFF0u;
  std::memcpy(&bad[24], &n, 4);  // the count, after magic, version, codec, columns and key
  const uint32_t crc = static_cast<uint32_t>(crc32(0L, reinterpret_cast<const Bytef*>(bad.data()),
                                                   static_cast<uInt>(bad.size() - 4)));
  std::memcpy(&bad[bad.size() - 4], &crc, 4);
  std::vector<Hypersurfel> out;
  const Status s = decode_tile_block(bad, g, key, "seg@0", &out);
  EXPECT_TRUE(s.is_corruption()) << s.to_string();
  EXPECT_TRUE(out.empty());
}

TEST(Grid, FrameTimesMapToTheirFramesTile) {
  Grid g;
  g.fps = 30;
  g.cell_frames = 8;
  g.cell_size = 1.0;
  const float p[3] = {0.5f, -0.5f, 2.5f};
  for (int f = 0; f < 100; ++f) {
    const TileKey k = g.key_of(p, static_cast<float>(f / 30.0));
    EXPECT_EQ(k.t, f / 8) << "frame " << f;
    EXPECT_EQ(k.x, 0);
    EXPECT_EQ(k.y, -1);
    EXPECT_EQ(k.z, 2);
  }
  EXPECT_NE(TileKey({1, 2, 3, 4}).hash(), TileKey({4, 3, 2, 1}).hash());
}

}  // namespace
}  // namespace hv
