// Capture manifest parsing: valid input, and every kind of bad input named precisely.
#include "ingest/capture.h"

#include <gtest/gtest.h>

#include "tests/support/test_support.h"

namespace hv {
namespace {

const char* kValid = R"(format = 1
name = "t"
fps = 30.0
frames = [2, 5]
units_per_metre = 1.0

[[camera]]
name = "a"
width = 64
height = 48
K = [[50.0, 0.0, 31.5], [0.0, 50.0, 23.5], [0.0, 0.0, 1.0]]
world_to_camera = [[1.0, 0.0, 0.0, 0.1], [0.0, 1.0, 0.0, 0.2], [0.0, 0.0, 1.0, 0.3]]
colour = "a/c-{frame:03}.png"
depth = "a/d-{frame}.png"
depth_encoding = { kind = "png16", scale = 1000.0 }

[[camera]]
name = "b"
width = 64
height = 48
K = [[50.0, 0.0, 31.5], [0.0, 50.0, 23.5], [0.0, 0.0, 1.0]]
position = [1.0, 2.0, 3.0]
orientation = [0.7071067811865476, 0.0, 0.7071067811865476, 0.0]
origin = "bottom-left"
colour = "/abs/b-{frame:04}.jpg"
depth = "b/d-{frame:04}.png"
depth_encoding = { kind = "msr-inverse8", min_z = 44.0, max_z = 120.0, z = "world" }
)";

class CaptureTest : public ::testing::Test {
 protected:
  Status load(const std::string& text, Capture* c) {
    test::write_text(path_, text);
    return load_capture(path_, c);
  }
  // Loads kValid with `from` replaced by `to`; expects an error containing every needle.
  void expect_error(const std::string& from, const std::string& to,
                    const std::vector<std::string>& needles) {
    std::string text = kValid;
    const size_t p = text.find(from);
    ASSERT_NE(p, std::string::npos) << from;
    text.replace(p, from.size(), to);
    Capture c;
    Status s = load(text, &c);
    ASSERT_FALSE(s.is_ok()) << "accepted: " << to;
    for (const std::string& n : needles) {
      EXPECT_NE(s.message().find(n), std::string::npos) << "'" << n << "' not in: " << s.message();
    }
  }
  test::ScratchDir dir_{"capture"};
  const std::string path_ = dir_ / "capture.toml";
};

TEST_F(CaptureTest, ValidManifestLoads) {
  Capture c;
  Status s = load(kValid, &c);
  ASSERT_TRUE(s.is_ok()) << s.to_string();
  EXPECT_EQ(c.frame_count(), 4);
  ASSERT_EQ(c.cameras.size(), 2u);
  EXPECT_EQ(c.resolve(c.cameras[0].colour, 7), dir_.path() + "/a/c-007.png");
  EXPECT_EQ(c.resolve(c.cameras[0].depth, 7), dir_.path() + "/a/d-7.png");
  EXPECT_EQ(c.resolve(c.cameras[1].colour, 7), "/abs/b-0007.jpg");
  EXPECT_EQ(c.cameras[0].encoding.kind, DepthEncoding::Kind::kPng16);
  EXPECT_TRUE(c.cameras[1].encoding.world_z);
  EXPECT_TRUE(c.cameras[1].camera.bottom_left_origin);
  // position + orientation (camera -> world) gives centre = position.
  EXPECT_LT((c.cameras[1].camera.centre() - Eigen::Vector3d(1, 2, 3)).norm(), 1e-12);
  // 90 degrees about y: the camera looks along world +x.
  EXPECT_LT((Eigen::Vector3d(c.cameras[1].camera.R.row(2)) - Eigen::Vector3d(1, 0, 0)).norm(),
            1e-9);
}

TEST_F(CaptureTest, WrittenManifestReadsBackIdentically) {
  Capture c, d;
  ASSERT_TRUE(load(kValid, &c).is_ok());
  ASSERT_TRUE(save_capture(c, dir_ / "copy.toml").is_ok());
  ASSERT_TRUE(load_capture(dir_ / "copy.toml", &d).is_ok());
  EXPECT_EQ(capture_to_toml(c), capture_to_toml(d));
  EXPECT_EQ(c.cameras[1].camera.R, d.cameras[1].camera.R) << "doubles round-trip exactly";
  EXPECT_EQ(c.fingerprint(), d.fingerprint());
}

// depth_error (the renderer's, docs/format/capture.md) is written back as read, is not
// part of the fingerprint a resumed ingest checks, and out of [0, 0.5] names its line.
TEST_F(CaptureTest, DepthErrorRoundTripsAndABadOneNamesItsLine) {
  Capture c, d;
  ASSERT_TRUE(load(kValid, &c).is_ok());
  EXPECT_EQ(c.cameras[0].camera.depth_error, 0.0);
  const std::string before = c.fingerprint();
  c.cameras[1].camera.depth_error = 0.0125;
  ASSERT_TRUE(save_capture(c, dir_ / "copy.toml").is_ok());
  ASSERT_TRUE(load_capture(dir_ / "copy.toml", &d).is_ok());
  EXPECT_EQ(d.cameras[1].camera.depth_error, 0.0125);
  EXPECT_EQ(d.cameras[0].camera.depth_error, 0.0);
  EXPECT_EQ(c.fingerprint(), before) << "ingest makes the same store with any depth_error";
  const std::string ok = "depth = \"b/d-{frame:04}.png\"";
  expect_error(ok, ok + "\ndepth_error = -0.01",
               {"capture.toml:27:", "'camera[1].depth_error' must be in [0, 0.5]"});
  expect_error(ok, ok + "\ndepth_error = 0.6", {"capture.toml:27:", "camera[1].depth_error"});
  expect_error(ok, ok + "\ndepth_error = \"1%\"", {"capture.toml:27:", "must be a number"});
}

TEST_F(CaptureTest, MisspeltKeyIsNamedWithLineAndSuggestion) {
  expect_error(
      "width = 64\nheight = 48\nK = [[50.0, 0.0, 31.5]",
      "widht = 64\nheight = 48\nK = [[50.0, 0.0, 31.5]",
      {"capture.toml:9:1", "unknown key 'camera[0].widht'", "did you mean 'camera[0].width'"});
  expect_error("units_per_metre", "units_per_meter",
               {"capture.toml:5:", "did you mean 'units_per_metre'"});
}

TEST_F(CaptureTest, UnknownDepthEncodingIsNamed) {
  expect_error(
      "kind = \"png16\"", "kind = \"png8\"",
      {"capture.toml:15:", "unknown depth encoding 'png8'", "camera[0].depth_encoding.kind"});
}

TEST_F(CaptureTest, SingularIntrinsicsAreRejected) {
  expect_error("K = [[50.0, 0.0, 31.5]", "K = [[0.0, 0.0, 31.5]", {"capture.toml:11:", "singular"});
}

TEST_F(CaptureTest, NonRotationPoseIsRejected) {
  expect_error("[[1.0, 0.0, 0.0, 0.1]", "[[2.0, 0.0, 0.0, 0.1]",
               {"capture.toml:12:", "camera[0]", "not a rotation"});
  expect_error("[[1.0, 0.0, 0.0, 0.1], [0.0, 1.0, 0.0, 0.2]",
               "[[0.0, 1.0, 0.0, 0.1], [1.0, 0.0, 0.0, 0.2]",
               {"not a rotation", "det R = -1"});  // a reflection
  expect_error("orientation = [0.7071067811865476", "orientation = [0.9",
               {"not a unit quaternion"});
}

TEST_F(CaptureTest, StructuralErrorsAreNamed) {
  expect_error("fps = 30.0\n", "", {"missing key 'fps'"});
  expect_error("frames = [2, 5]", "frames = [5, 2]", {"capture.toml:4:", "'frames'"});
  expect_error("width = 64", "width = \"64\"", {"'camera[0].width' must be an integer"});
  expect_error("depth = \"a/d-{frame}.png\"\n", "", {"missing key 'camera[0].depth'"});
  expect_error("name = \"t\"", "name = \"t", {"capture.toml:2:"});  // TOML syntax error
  expect_error("origin = \"bottom-left\"", "origin = \"bottom\"", {"camera[1].origin"});
  Capture c;
  Status s = load_capture(dir_ / "nope.toml", &c);
  EXPECT_TRUE(s.is_not_found()) << s.to_string();
}

TEST(FramePattern, ExpandsWidths) {
  EXPECT_EQ(expand_frame_pattern("x{frame}y", 7), "x7y");
  EXPECT_EQ(expand_frame_pattern("x{frame:04}y", 7), "x0007y");
  EXPECT_EQ(expand_frame_pattern("{frame:03}-{frame}", 12), "012-12");
  EXPECT_EQ(expand_frame_pattern("no-frame", 12), "no-frame");
}

TEST_F(CaptureTest, HugeNumbersAndUnboundedFrameFieldsAreErrorsNotUndefinedBehaviour) {
  expect_error("frames = [2, 5]", "frames = [0, 3.4e38]",
               {"capture.toml:4:", "'frames'", "<= 268435455"});
  expect_error("frames = [2, 5]", "frames = [-1e300, 5]", {"capture.toml:4:", "'frames'"});
  expect_error("width = 64", "width = 99999999999",
               {"capture.toml:", "'camera[0].width' is out of range"});
  expect_error("a/c-{frame:03}.png", "a/c-{frame:32}.png",
               {"capture.toml:", "'camera[0].colour'", "bad frame field '{frame:32}'"});
  expect_error("a/d-{frame}.png", "a/d-{frame:2147483647}.png",
               {"'camera[0].depth'", "bad frame field"});
  expect_error("a/d-{frame}.png", "a/d-{frame:x}.png",
               {"'camera[0].depth'", "bad frame field '{frame:x}'"});
  expect_error("name = \"t\"", "name = \"t\" \xc2\xa0",
               {"capture.toml:2:", "non-ASCII character outside a string"});
  expect_error("name = \"t\"", "name = \"t\xed\xa0\x80\"", {"capture.toml:2:", "not valid UTF-8"});
  EXPECT_EQ(expand_frame_pattern("{frame:10}", 7), "0000000007");
  EXPECT_EQ(expand_frame_pattern("{frame:010}", 7), "0000000007");
}

}  // namespace
}  // namespace hv
