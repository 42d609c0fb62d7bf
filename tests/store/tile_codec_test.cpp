#include "store/tile_codec.h"

#include <gtest/gtest.h>
#include <zlib.h>
#include <zstd.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>

#include "tests/support/surfels.h"
#include "tests/support/test_support.h"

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
    for (int a = 0; a < 3; ++a)
      worst = std::max(worst, std::abs(double(out[i].position[a]) - in[i].position[a]));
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
  EXPECT_TRUE(
      decode_tile_block(b.bytes.substr(0, b.bytes.size() / 2), g, key, "x", &out).is_corruption());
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
  const uint32_t crc = static_cast<uint32_t>(
      crc32(0L, reinterpret_cast<const Bytef*>(bad.data()), static_cast<uInt>(bad.size() - 4)));
  std::memcpy(&bad[bad.size() - 4], &crc, 4);
  std::vector<Hypersurfel> out;
  const Status s = decode_tile_block(bad, g, key, "seg@0", &out);
  EXPECT_TRUE(s.is_corruption()) << s.to_string();
  EXPECT_TRUE(out.empty());
}

// Two cameras as a calibration gives them: R orthonormal only to about 1e-4 (the MSR
// sample's is), a little skew; with `distortion`, the second has radial distortion.
std::vector<Camera> test_rig(bool distortion) {
  std::vector<Camera> rig(2);
  for (int i = 0; i < 2; ++i) {
    Camera& c = rig[i];
    c.width = 320;
    c.height = 240;
    c.K << 300.0 + 7 * i, -0.65, 160.2, 0, 301.5, 119.7, 0, 0, 1;
    const double a = 0.3 * i;
    c.R << std::cos(a), -0.0058, std::sin(a), 0.004, 0.99996, 0.0072, -std::sin(a), -0.0058,
        std::cos(a);
    c.t = Eigen::Vector3d(0.1 * i - 0.2, 0.05, 0.3);
  }
  if (distortion) rig[1].k1 = -0.05;
  return rig;
}

// n samples back-projected as ingest does (Eq. 1-2 in ingest/src/backproject.cpp): pixel,
// depth and depth slopes drawn at random, every other attribute as random_surfels.
std::vector<Hypersurfel> camera_surfels(const Grid& g, const TileKey& key,
                                        const std::vector<Camera>& rig, size_t n, uint32_t seed) {
  std::vector<Hypersurfel> out = test::random_surfels(g, key, n, seed);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> px(0, 319), py(0, 239), depth(0.8, 4.0),
      slope(-0.02, 0.02);
  for (Hypersurfel& s : out) {
    s.camera = static_cast<uint16_t>(rng() % rig.size());
    const Camera& cam = rig[s.camera];
    const double u = std::floor(px(rng)), v = std::floor(py(rng)), d = depth(rng);
    const double du = slope(rng), dv = slope(rng);
    const Eigen::Vector3d r0 = cam.ray(u, v), c = cam.centre();
    const Eigen::Vector3d x = d * r0 + c;
    const Eigen::Vector3d t1 = (d + du) * cam.ray(u + 1, v) - d * r0;  // Eq. (1)
    const Eigen::Vector3d t2 = (d + dv) * cam.ray(u, v + 1) - d * r0;  // Eq. (2)
    for (int k = 0; k < 3; ++k) {
      s.position[k] = static_cast<float>(x[k]);
      s.t1[k] = static_cast<float>(t1[k]);
      s.t2[k] = static_cast<float>(t2[k]);
    }
    derive_normal(&s);
  }
  return out;
}

size_t decode_and_compare(const EncodedBlock& b, const Grid& g,
                          const std::vector<Hypersurfel>& in) {
  std::vector<Hypersurfel> out;
  EXPECT_TRUE(decode_tile_block(b.bytes, g, b.key, "test", &out).is_ok());
  EXPECT_EQ(out.size(), in.size());
  size_t same = 0;
  for (size_t i = 0; i < std::min(in.size(), out.size()); ++i) same += out[i] == in[i];
  return same;
}

// The tangents are stored as their camera's prediction (two depth slopes) plus residual
// bits: exact, and far smaller than the floats, as long as the samples came from the rig.
TEST(TileCodec, TangentsPredictedFromTheRigAreExactAndSmaller) {
  const Grid g = test_grid();
  const TileKey key{0, 0, 0, 0};
  const std::vector<Camera> rig = test_rig(false);
  const auto in = camera_surfels(g, key, rig, 20000, 11);
  const EncodedBlock with =
      encode_tile_block(g, TileCodec::kZstd, 1, key, in.data(), in.size(), rig);
  const EncodedBlock without = encode_tile_block(g, TileCodec::kZstd, 1, key, in.data(), in.size());
  EXPECT_EQ(decode_and_compare(with, g, in), in.size());
  EXPECT_EQ(decode_and_compare(without, g, in), in.size());
  const double a = static_cast<double>(with.bytes.size()) / in.size();
  const double b = static_cast<double>(without.bytes.size()) / in.size();
  std::printf("bytes a sample: %.2f with the rig's prediction, %.2f without\n", a, b);
  EXPECT_LT(a, b - 10.0) << "the six tangent floats should shrink to about two";
}

// 3000 samples no rig predicts: cameras 0-7 (test_rig has 2), random tangents, and an
// infinite, a NaN, a negative-zero and a denormal tangent component.
std::vector<Hypersurfel> unpredictable_surfels(const Grid& g, const TileKey& key, uint32_t seed) {
  auto in = test::random_surfels(g, key, 3000, seed);
  in[0].t1[0] = std::numeric_limits<float>::infinity();
  in[1].t2[2] = std::numeric_limits<float>::quiet_NaN();
  in[2].t1[1] = -0.0f;
  in[3].t2[0] = std::numeric_limits<float>::denorm_min();
  for (Hypersurfel* s : {&in[0], &in[1], &in[2], &in[3]}) derive_normal(s);
  return in;
}

// What the prediction cannot know (a sample moved by an edit, a camera outside the rig,
// tangents of any value) costs bytes, never bits.
TEST(TileCodec, TangentsTheRigCannotPredictAreStillExact) {
  const Grid g = test_grid();
  const TileKey key{2, 0, -1, 1};
  const std::vector<Camera> rig = test_rig(true);
  const auto in = unpredictable_surfels(g, key, 12);
  const EncodedBlock b = encode_tile_block(g, TileCodec::kZstd, 3, key, in.data(), in.size(), rig);
  std::vector<Hypersurfel> out;
  ASSERT_TRUE(decode_tile_block(b.bytes, g, key, "test", &out).is_ok());
  ASSERT_EQ(out.size(), in.size());
  EXPECT_EQ(std::memcmp(out.data(), in.data(), in.size() * sizeof(Hypersurfel)), 0);
  // A captured sample (its camera predicts) whose tangent is not finite: its slope is not
  // either, and nothing is predicted from it.
  auto cam = camera_surfels(g, TileKey{0, 0, 0, 0}, rig, 2000, 13);
  auto odd = cam;
  odd[5].t1[0] = std::numeric_limits<float>::infinity();
  odd[6].t2[1] = std::numeric_limits<float>::quiet_NaN();
  for (Hypersurfel* s : {&odd[5], &odd[6]}) derive_normal(s);
  const EncodedBlock c =
      encode_tile_block(g, TileCodec::kZstd, 3, TileKey{0, 0, 0, 0}, odd.data(), odd.size(), rig);
  out.clear();
  ASSERT_TRUE(decode_tile_block(c.bytes, g, c.key, "test", &out).is_ok());
  ASSERT_EQ(out.size(), odd.size());
  EXPECT_EQ(std::memcmp(out.data(), odd.data(), odd.size() * sizeof(Hypersurfel)), 0);
  // And q16 keeps the tangents exact too (only positions are quantised).
  const EncodedBlock q = encode_tile_block(g, TileCodec::kZstdQ16, 3, TileKey{0, 0, 0, 0},
                                           cam.data(), cam.size(), rig);
  out.clear();
  ASSERT_TRUE(decode_tile_block(q.bytes, g, q.key, "test", &out).is_ok());
  for (size_t i = 0; i < cam.size(); ++i) {
    ASSERT_EQ(std::memcmp(out[i].t1, cam[i].t1, 12), 0) << i;
    ASSERT_EQ(std::memcmp(out[i].t2, cam[i].t2, 12), 0) << i;
  }
}

// The lossy codec (docs/format/store.md, "Lossy codec"): a captured sample keeps its
// depth along its camera's axis to half a step and its pixel to 1/512, its tangents'
// tilt to 0.09 degrees (plus the 1/1024 the prediction may miss by); every other field
// exactly. Encoding what it decoded gives the same block, so a selection or an edit that
// rewrites a tile loses nothing more.
TEST(TileCodec, LossyCodecKeepsCapturedSamplesWithinItsStatedErrors) {
  const Grid g = test_grid();
  const TileKey key{0, 0, 0, 0};
  for (bool distortion : {false, true}) {
    const std::vector<Camera> rig = test_rig(distortion);
    const auto in = camera_surfels(g, key, rig, 20000, 21);
    const EncodedBlock b =
        encode_tile_block(g, TileCodec::kZstdLossy, 1, key, in.data(), in.size(), rig);
    std::vector<Hypersurfel> out;
    ASSERT_TRUE(decode_tile_block(b.bytes, g, key, "test", &out).is_ok());
    ASSERT_EQ(out.size(), in.size());
    const double depth_bound = codec_position_error(g, TileCodec::kZstdLossy);
    EXPECT_NEAR(depth_bound, 0.5 * 0.5 / 8192, 1e-12);
    double worst_depth = 0, worst_lateral_px = 0, worst_tilt_deg = 0, worst_normal_deg = 0,
           worst_normal_60 = 0;
    for (size_t i = 0; i < in.size(); ++i) {
      const Camera& cam = rig[in[i].camera];
      const Eigen::Matrix3d a = cam.R.transpose() * cam.K.inverse();
      const Eigen::Vector3d c = cam.centre(), z = cam.R.inverse().col(2);
      const Eigen::Vector3d xi = Eigen::Vector3f(in[i].position).cast<double>();
      const Eigen::Vector3d xo = Eigen::Vector3f(out[i].position).cast<double>();
      const double di = z.dot(xi - c), dout = z.dot(xo - c);
      worst_depth = std::max(worst_depth, std::abs(dout - di));
      // Across the ray, in pixels: (u, v) of each on the plane z . r = 1.
      const Eigen::Vector3d uv_i = a.inverse() * ((xi - c) / di),
                            uv_o = a.inverse() * ((xo - c) / dout);
      worst_lateral_px =
          std::max({worst_lateral_px, std::abs(uv_o[0] - uv_i[0]), std::abs(uv_o[1] - uv_i[1])});
      for (int which = 0; which < 2; ++which) {
        const Eigen::Vector3d ti = Eigen::Vector3f(which ? in[i].t2 : in[i].t1).cast<double>();
        const Eigen::Vector3d to = Eigen::Vector3f(which ? out[i].t2 : out[i].t1).cast<double>();
        const double step = a.col(which).norm();  // a pixel's step at depth 1
        const double tilt_i = std::atan(z.dot(ti) / (di * step)),
                     tilt_o = std::atan(z.dot(to) / (dout * step));
        worst_tilt_deg = std::max(worst_tilt_deg, std::abs(tilt_o - tilt_i) * 180 / M_PI);
      }
      const Eigen::Vector3f ni(in[i].normal), no(out[i].normal);
      const double err = std::acos(std::min(1.0f, ni.dot(no))) * 180.0 / M_PI;
      worst_normal_deg = std::max(worst_normal_deg, err);
      const double facing =
          std::abs(ni.cast<double>().dot((xi - c).normalized()));  // cos of the grazing angle
      if (facing > 0.5) worst_normal_60 = std::max(worst_normal_60, err);
      Hypersurfel x = out[i];
      std::copy(in[i].position, in[i].position + 3, x.position);
      std::copy(in[i].t1, in[i].t1 + 3, x.t1);
      std::copy(in[i].t2, in[i].t2 + 3, x.t2);
      std::copy(in[i].normal, in[i].normal + 3, x.normal);
      ASSERT_EQ(x, in[i]) << "only positions and tangents may change";
    }
    std::printf(
        "[ figures  ] lossy codec%s: depth error %.2f um (bound %.2f), across the ray %.5f px, "
        "tilt %.4f "
        "degrees, normals %.3f degrees (%.3f within 60 degrees of the ray)\n",
        distortion ? " (radial distortion)" : "", worst_depth * 1e6, depth_bound * 1e6,
        worst_lateral_px, worst_tilt_deg, worst_normal_deg, worst_normal_60);
    EXPECT_LE(worst_depth, depth_bound + 2e-7);  // + float rounding of the position
    EXPECT_LE(worst_lateral_px, 1.0 / 512 + 1e-4);
    EXPECT_LE(worst_tilt_deg,
              0.5 * 90.0 / 511 + (distortion ? 0.06 : 1e-3));  // + the prediction's tolerance
    EXPECT_GT(worst_depth, 0.0) << "the codec should actually quantise";
    const EncodedBlock again =
        encode_tile_block(g, TileCodec::kZstdLossy, 1, key, out.data(), out.size(), rig);
    EXPECT_EQ(again.bytes, b.bytes) << "encoding decoded samples must give the same block";
    for (size_t i = 0; i < out.size(); ++i) {
      const float p[4] = {out[i].position[0], out[i].position[1], out[i].position[2], out[i].t};
      for (int k = 0; k < 4; ++k) {
        ASSERT_TRUE(b.bounds.lo[k] <= p[k] && p[k] <= b.bounds.hi[k])
            << "the block's bounds are of the decoded positions";
      }
    }
  }
}

// What the lossy codec cannot predict keeps its tangents exactly: random tangents,
// cameras outside the rig (positions then 16-bit in the tile, as zstd-q16), a sample
// behind its camera, non-finite values.
TEST(TileCodec, LossyCodecKeepsWhatTheRigCannotPredict) {
  const Grid g = test_grid();
  const TileKey key{2, 0, -1, 1};
  const std::vector<Camera> rig = test_rig(true);
  const auto in = unpredictable_surfels(g, key, 22);
  const EncodedBlock b =
      encode_tile_block(g, TileCodec::kZstdLossy, 3, key, in.data(), in.size(), rig);
  std::vector<Hypersurfel> out;
  ASSERT_TRUE(decode_tile_block(b.bytes, g, key, "test", &out).is_ok());
  ASSERT_EQ(out.size(), in.size());
  const double q16 = codec_position_error(g, TileCodec::kZstdQ16) + 1e-6;
  size_t outside_rig = 0;
  for (size_t i = 0; i < in.size(); ++i) {
    ASSERT_EQ(std::memcmp(out[i].t1, in[i].t1, 12), 0) << i;
    ASSERT_EQ(std::memcmp(out[i].t2, in[i].t2, 12), 0) << i;
    double err = 0;
    for (int a = 0; a < 3; ++a)
      err = std::max(err, std::abs(double(out[i].position[a]) - in[i].position[a]));
    if (in[i].camera >= rig.size()) {
      ++outside_rig;
      ASSERT_LE(err, q16) << i;
    } else {
      // On its camera's ray (a depth step moves it at most 4 along it: further off the
      // axis it goes as 16-bit, as behind the camera), to within float rounding.
      ASSERT_LE(err, 4 * codec_position_error(g, TileCodec::kZstdLossy) + 1e-6) << i;
    }
  }
  EXPECT_GT(outside_rig, 2000u);
}

// tests/store/data/block-v2.hvblk was written by hv's codec at block version 2 (tangents
// as plain floats) from random_surfels(grid, {1, -1, 2, 0}, 120, seed 2002) at level 3.
TEST(TileCodec, BlockVersion2IsRead) {
  const Grid g = test_grid();
  const TileKey key{1, -1, 2, 0};
  std::ifstream f(std::string(HV_SOURCE_DIR) + "/tests/store/data/block-v2.hvblk",
                  std::ios::binary);
  ASSERT_TRUE(f.good());
  std::stringstream bytes;
  bytes << f.rdbuf();
  ASSERT_EQ(bytes.str()[4], 2) << "the fixture is a version 2 block";
  std::vector<Hypersurfel> out;
  ASSERT_TRUE(decode_tile_block(bytes.str(), g, key, "block-v2", &out).is_ok());
  const auto want = test::random_surfels(g, key, 120, 2002);
  ASSERT_EQ(out.size(), want.size());
  for (size_t i = 0; i < want.size(); ++i) ASSERT_EQ(out[i], want[i]) << i;
}

// tests/store/data/block-v3-{zstd,zstd-q16,lossy}.hvblk were written by hv's codec at
// block version 3 (tangent residuals as six dense u32 lanes a sample) from
// camera_surfels(grid, {1, -1, 2, 0}, test_rig(true), 300, seed 3003) at level 1. They
// read as the same samples as the same input written now (block version 4).
TEST(TileCodec, BlockVersion3IsRead) {
  const Grid g = test_grid();
  const TileKey key{1, -1, 2, 0};
  const std::vector<Camera> rig = test_rig(true);
  const auto in = camera_surfels(g, key, rig, 300, 3003);
  for (TileCodec c : {TileCodec::kZstd, TileCodec::kZstdQ16, TileCodec::kZstdLossy}) {
    const std::string name = std::string("block-v3-") + codec_name(c) + ".hvblk";
    const std::string v3 =
        test::read_text(std::string(HV_SOURCE_DIR) + "/tests/store/data/" + name);
    ASSERT_GT(v3.size(), 8u) << name;
    ASSERT_EQ(v3[4], 3) << name << " is a version 3 block";
    std::vector<Hypersurfel> old_out, new_out;
    ASSERT_TRUE(decode_tile_block(v3, g, key, name, &old_out).is_ok()) << name;
    const EncodedBlock now = encode_tile_block(g, c, 1, key, in.data(), in.size(), rig);
    ASSERT_EQ(now.bytes[4], 4) << "written at block version 4";
    ASSERT_TRUE(decode_tile_block(now.bytes, g, key, "now", &new_out).is_ok());
    ASSERT_EQ(old_out.size(), in.size()) << name;
    for (size_t i = 0; i < in.size(); ++i) {
      ASSERT_EQ(old_out[i], new_out[i]) << name << " sample " << i;
      if (c == TileCodec::kZstd) {
        ASSERT_EQ(old_out[i], in[i]) << name << " sample " << i;
      }
    }
  }
}

// Block version 4's residual column: a layout byte (1: sparse), lane masks, then the
// nonzero lanes. A block whose checksum is right but whose column is inconsistent is
// corruption, and adds nothing.
TEST(TileCodec, ResidualMasksThatDisagreeWithTheirValuesAreCorruption) {
  const Grid g = test_grid();
  const TileKey key{0, 0, 0, 0};
  const std::vector<Camera> rig = test_rig(false);
  const auto in = camera_surfels(g, key, rig, 500, 17);
  const EncodedBlock b = encode_tile_block(g, TileCodec::kZstd, 1, key, in.data(), in.size(), rig);
  // The block rebuilt with column 13 (the residuals) changed by `edit`, checksum fixed.
  auto rebuilt = [&](const std::function<void(std::string*)>& edit) {
    const std::string& src = b.bytes;
    const size_t ncol = static_cast<uint8_t>(src[7]), header = 28;
    std::string dir = src.substr(header, ncol * 12), payloads;
    size_t at = header + ncol * 12;
    for (size_t ci = 0; ci < ncol; ++ci) {
      uint32_t raw_size, comp_size;
      std::memcpy(&raw_size, &dir[ci * 12 + 4], 4);
      std::memcpy(&comp_size, &dir[ci * 12 + 8], 4);
      std::string payload = src.substr(at, comp_size);
      at += comp_size;
      if (dir[ci * 12] == 13) {
        std::string raw(raw_size, '\0');
        EXPECT_EQ(ZSTD_decompress(raw.data(), raw.size(), payload.data(), payload.size()),
                  raw.size());
        edit(&raw);
        payload.assign(ZSTD_compressBound(raw.size()), '\0');
        payload.resize(ZSTD_compress(payload.data(), payload.size(), raw.data(), raw.size(), 1));
        raw_size = static_cast<uint32_t>(raw.size());
        comp_size = static_cast<uint32_t>(payload.size());
        std::memcpy(&dir[ci * 12 + 4], &raw_size, 4);
        std::memcpy(&dir[ci * 12 + 8], &comp_size, 4);
      }
      payloads += payload;
    }
    std::string out = src.substr(0, header) + dir + payloads + "0000";
    const uint32_t crc = static_cast<uint32_t>(
        crc32(0L, reinterpret_cast<const Bytef*>(out.data()), static_cast<uInt>(out.size() - 4)));
    std::memcpy(&out[out.size() - 4], &crc, 4);
    return out;
  };
  std::vector<Hypersurfel> out;
  char layout = -1;
  ASSERT_TRUE(
      decode_tile_block(rebuilt([&](std::string* r) { layout = (*r)[0]; }), g, key, "same", &out)
          .is_ok());
  EXPECT_EQ(layout, 1) << "the default codec's residuals are mostly zero: sparse";
  ASSERT_EQ(out.size(), in.size());
  for (size_t i = 0; i < in.size(); ++i) ASSERT_EQ(out[i], in[i]) << i;
  struct Case {
    const char* what;
    std::function<void(std::string*)> edit;
  } cases[] = {
      {"a lane marked more or fewer than the values",
       [](std::string* r) {
         const auto m = static_cast<uint8_t>((*r)[1]);
         (*r)[1] = static_cast<char>(m ? m & (m - 1) : 1);
       }},
      {"a seventh lane", [](std::string* r) { (*r)[2] = static_cast<char>((*r)[2] | 0x40); }},
      {"an unknown layout", [](std::string* r) { (*r)[0] = 2; }},
      {"dense, but not 24 bytes a sample", [](std::string* r) { (*r)[0] = 0; }},
      {"a value too many", [](std::string* r) { r->append(4, '\1'); }},
      {"no room for the masks", [&](std::string* r) { r->resize(in.size() - 4); }},
      {"no layout byte", [&](std::string* r) { r->erase(0, 1); }},
  };
  for (const Case& c : cases) {
    out.clear();
    const Status s = decode_tile_block(rebuilt(c.edit), g, key, "seg@0", &out);
    EXPECT_TRUE(s.is_corruption()) << c.what << ": " << s.to_string();
    EXPECT_TRUE(out.empty()) << c.what;
  }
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
