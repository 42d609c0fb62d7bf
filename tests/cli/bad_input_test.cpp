// Bad input through the hv binary: a clear message naming the file and key or line, a
// non-zero exit, and the store exactly as it was.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <regex>

#include "ingest/ingest.h"
#include "ingest/synth/synth.h"
#include "tests/support/synth_store.h"
#include "tests/support/test_support.h"

namespace hv {
namespace {

namespace fs = std::filesystem;

// A 6-frame synthetic capture; the store holds frames 0-2 (manifest A), and every case
// tries to add frames 3-5 (manifest B) with one thing wrong.
class BadInputTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    base_ = new test::ScratchDir("badinput");
    const SynthOptions o = test::synth_options(2, 64, 48, 6);
    Capture cap;
    ASSERT_TRUE(synthesise(o, *base_ / "cap", &cap).is_ok());
    const std::string toml = test::read_text(cap.path);
    test::write_text(
        *base_ / "cap/a.toml",
        std::regex_replace(toml, std::regex("frames = \\[0, 5\\]"), "frames = [0, 2]"));
    test::write_text(
        *base_ / "cap/b.toml",
        std::regex_replace(toml, std::regex("frames = \\[0, 5\\]"), "frames = [3, 5]"));
    const test::RunResult r =
        test::run_hv("ingest -q " + *base_ / "cap/a.toml" + " " + *base_ / "store");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    digest_ = new std::string(test::store_digest(*base_ / "store"));
  }
  static void TearDownTestSuite() {
    delete base_;
    delete digest_;
  }
  void SetUp() override {
    fs::copy(*base_ / "cap", dir_ / "cap", fs::copy_options::recursive);
    fs::copy(*base_ / "store", dir_ / "store", fs::copy_options::recursive);
  }
  std::string cap(const std::string& f) const { return dir_ / ("cap/" + f); }
  void edit_manifest(const std::string& from, const std::string& to) {
    std::string t = test::read_text(cap("b.toml"));
    const size_t p = t.find(from);
    ASSERT_NE(p, std::string::npos) << from;
    t.replace(p, from.size(), to);
    test::write_text(cap("b.toml"), t);
  }
  // Runs the ingest of manifest B and checks the failure and the untouched store.
  void expect_failure(const std::vector<std::string>& needles, int code = 1) {
    const test::RunResult r = test::run_hv("ingest -q " + cap("b.toml") + " " + dir_ / "store");
    EXPECT_EQ(r.exit_code, code) << r.output;
    for (const std::string& n : needles)
      EXPECT_NE(r.output.find(n), std::string::npos) << "'" << n << "' not in: " << r.output;
    // libpng prints its own "libpng error:" line straight to stderr; everything else is ours.
    std::string ours;
    for (size_t a = 0, b; a < r.output.size(); a = b + 1) {
      b = r.output.find('\n', a);
      if (b == std::string::npos) b = r.output.size();
      const std::string line = r.output.substr(a, b - a);
      if (line.rfind("libpng", 0) != 0) ours += line + "\n";
    }
    EXPECT_EQ(ours.rfind("hv ingest: error: ", 0), 0u) << r.output;
    const long lines = std::count(ours.begin(), ours.end(), '\n');
    EXPECT_LE(lines, 2) << "one clear line (plus the resume hint): " << r.output;
    EXPECT_EQ(test::store_digest(dir_ / "store"), *digest_) << "the store must read as before";
  }
  void write_depth(const std::string& file, int w, int h, float poison) {
    std::vector<float> d(static_cast<size_t>(w) * h, 3.0f);
    d[d.size() / 2] = poison;
    auto out = OIIO::ImageOutput::create(file);
    OIIO::ImageSpec spec(w, h, 1, OIIO::TypeDesc::FLOAT);
    ASSERT_TRUE(out->open(file, spec) && out->write_image(OIIO::TypeDesc::FLOAT, d.data()) &&
                out->close());
  }
  static test::ScratchDir* base_;
  static std::string* digest_;
  test::ScratchDir dir_{"badcase"};
};
test::ScratchDir* BadInputTest::base_ = nullptr;
std::string* BadInputTest::digest_ = nullptr;

TEST_F(BadInputTest, GoodInputIsAcceptedByTheSameHarness) {
  const test::RunResult r = test::run_hv("ingest -q " + cap("b.toml") + " " + dir_ / "store");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(test::store_digest(dir_ / "store"), *digest_);
}

TEST_F(BadInputTest, MissingFrameFile) {
  fs::remove(cap("cam1/colour-0004.png"));
  expect_failure({"cam1/colour-0004.png", "missing"});
}

TEST_F(BadInputTest, MismatchedImageSize) {
  write_depth(cap("cam0/depth-0003.exr"), 32, 24, 3.0f);
  expect_failure({"cam0/depth-0003.exr", "32x24", "64x48"});
}

TEST_F(BadInputTest, WrongBitDepth) {
  edit_manifest("depth_encoding = { kind = \"exr-metres\"",
                "depth_encoding = { kind = \"png16\", scale = 1000.0");
  edit_manifest("cam0/depth-{frame:04}.exr", "cam0/colour-{frame:04}.png");  // an 8-bit image
  expect_failure({"cam0/colour-0003.png", "16-bit", "wrong bit depth"});
}

TEST_F(BadInputTest, NaNDepth) {
  write_depth(cap("cam1/depth-0004.exr"), 64, 48, NAN);
  expect_failure({"cam1/depth-0004.exr", "(0, 24)", "is nan", "--resume"});
}

TEST_F(BadInputTest, NegativeDepth) {
  write_depth(cap("cam0/depth-0005.exr"), 64, 48, -1.0f);
  expect_failure({"cam0/depth-0005.exr", "is -1", ">= 0"});
}

TEST_F(BadInputTest, TruncatedImage) {
  const std::string f = cap("cam1/colour-0005.png");
  const std::string data = test::read_text(f);
  test::write_text(f, data.substr(0, data.size() / 2));
  expect_failure({"cam1/colour-0005.png", "truncated or corrupt"});
}

TEST_F(BadInputTest, SingularOrNonRotationPose) {
  const std::string t = test::read_text(cap("b.toml"));
  const size_t p = t.find("world_to_camera = [[");
  const size_t e = t.find(']', p + 20);
  std::string bad = t;
  bad.replace(p, e - p + 1, "world_to_camera = [[0.0, 0.0, 0.0, 0.0]");
  test::write_text(cap("b.toml"), bad);
  expect_failure({"b.toml:", "camera[0]", "not a rotation"});
}

TEST_F(BadInputTest, SingularIntrinsics) {
  edit_manifest("K = [[", "K = [[0.0, 0.0, 0.0], [");
  edit_manifest(", [0.0, 0.0, 1.0]]", "]");  // keep the shape: 3 rows
  expect_failure({"b.toml:", "camera[0].K", "singular"});
}

TEST_F(BadInputTest, UnknownDepthEncoding) {
  edit_manifest("kind = \"exr-metres\"", "kind = \"exr-millimetres\"");
  expect_failure(
      {"b.toml:", "unknown depth encoding 'exr-millimetres'", "camera[0].depth_encoding.kind"});
}

TEST_F(BadInputTest, MisspeltManifestKey) {
  edit_manifest("height = 48", "hieght = 48");
  expect_failure({"b.toml:", "unknown key 'camera[0].hieght'", "did you mean 'camera[0].height'"});
}

TEST_F(BadInputTest, StoreLockedByAnotherWriter) {
  std::unique_ptr<FileLock> lock;
  ASSERT_TRUE(Env::posix()->lock_file(dir_ / "store/LOCK", &lock).is_ok());
  expect_failure({"LOCK", "another hv process"}, 4);
}

TEST_F(BadInputTest, UnparsableMemoryBudget) {
  const test::RunResult r =
      test::run_hv("ingest --mem 12Q " + cap("b.toml") + " " + dir_ / "store");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--mem"), std::string::npos) << r.output;
  EXPECT_EQ(test::store_digest(dir_ / "store"), *digest_);
}

TEST_F(BadInputTest, TwoCamerasOfOneName) {
  edit_manifest("name = \"cam1\"", "name = \"cam0\"");
  expect_failure({"b.toml:", "camera[1] is named 'cam0', as camera[0] is"});
}

TEST_F(BadInputTest, NegativeThreads) {
  const test::RunResult r =
      test::run_hv("ingest --threads -1 " + cap("b.toml") + " " + dir_ / "store");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--threads"), std::string::npos) << r.output;
  EXPECT_EQ(test::store_digest(dir_ / "store"), *digest_);
}

// A mesh the OBJ reader would take leniently: each a clear error naming the line, and
// nothing composited.
TEST_F(BadInputTest, CorruptMeshes) {
  for (const auto& [obj, words] : std::vector<std::pair<std::string, std::string>>{
           {"v zz 1 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "m.obj:1: 'zz' is not a number (v line)"},
           {"v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
            "m.obj:1: 'nan' is not a finite number (v line)"},
           {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n",
            "m.obj:4: a face needs at least 3 vertices; this one has 2"},
           {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n", "m.obj:4: 'x' is not a face vertex"},
           {"v 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "m.obj:1: a 'v' line with 2 numbers"}}) {
    test::write_text(dir_ / "m.obj", obj);
    test::write_text(dir_ / "j.toml", "[job]\nstore = \"" + dir_ / "store" +
                                          "\"\n\n[[step]]\nop = \"composite.mesh\"\n"
                                          "mesh = \"" +
                                          dir_ / "m.obj" + "\"\nspacing = 0.05\n");
    const test::RunResult r = test::run_hv("run -q " + dir_ / "j.toml");
    EXPECT_EQ(r.exit_code, 1) << obj << r.output;
    EXPECT_NE(r.output.find(words), std::string::npos) << obj << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
    EXPECT_EQ(test::store_digest(dir_ / "store"), *digest_);
  }
}

TEST_F(BadInputTest, ASelectionsFramesOutsideTheJob) {
  test::write_text(
      dir_ / "j.toml",
      "[job]\nstore = \"" + dir_ / "store" +
          "\"\n\n[[step]]\nop = \"ops.select\"\n"
          "name = \"a\"\ntool = \"marquee\"\ncamera = \"cam0\"\nrect = [0, 0, 10, 10]\n"
          "frames = [0, 40]\n");
  const test::RunResult r = test::run_hv("run -q " + dir_ / "j.toml");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("option 'frames': frame 40 is not one of the job's frames 0.."),
            std::string::npos)
      << r.output;
  EXPECT_EQ(test::store_digest(dir_ / "store"), *digest_);
}

}  // namespace
}  // namespace hv
