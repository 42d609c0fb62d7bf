// hv run end to end: kill -9 + --resume and sharded runs give bit-identical outputs;
// golden images; the memory budget is honoured or refused clearly.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <map>
#include <thread>

#include "ops/ops.h"
#include "tests/support/synth_store.h"

namespace hv {
namespace {

namespace fs = std::filesystem;

test::SynthStore& synth() {
  static test::SynthStore* s = [] {
    SynthOptions o = test::small_synth(12);
    o.width = 96;
    o.height = 72;
    return new test::SynthStore(o);
  }();
  return *s;
}

std::string write_job(const std::string& dir) {
  const std::string job = dir + "/job.toml";
  test::write_text(job, R"([job]
store = ")" + synth().store +
                            R"("
capture = ")" + synth().capture.path +
                            R"("

[[step]]
op = "ops.slice"
kind = "time"

[[step]]
op = "render.splat"
camera = "cam1"
width = 192
height = 144
output = "${out}/cam1/f-{frame:03}"

[[step]]
op = "render.splat"
camera = "orbit"
width = 128
height = 96
output = "${out}/orbit/f-{frame:03}"

[[step]]
op = "export.points"
output = "${out}/pts/f-{frame:03}.ply"

[[step]]
op = "ops.slice"
kind = "line"
camera = "cam0"
from = [5, 40]
to = [90, 40]
thickness = 0.03

[[step]]
op = "render.splat"
camera = "auto"
output = "${out}/xt"
)");
  return job;
}

// The pixels of an image file as 8-bit RGBA (empty if unreadable).
std::vector<uint8_t> rgba8(const std::string& path, int* width = nullptr) {
  auto in = OIIO::ImageInput::open(path);
  if (!in) return {};
  std::vector<uint8_t> px(in->spec().image_pixels() * 4);
  if (!in->read_image(0, 0, 0, 4, OIIO::TypeDesc::UINT8, px.data())) return {};
  if (width) *width = in->spec().width;
  return px;
}

double mean_abs_diff(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
  double sum = 0;
  for (size_t i = 0; i < a.size(); ++i) sum += std::abs(int(a[i]) - int(b[i]));
  return a.empty() ? 1e9 : sum / a.size();
}

// Every file under root (relative path -> bytes).
std::map<std::string, std::string> tree(const std::string& root) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (e.is_regular_file())
      out[fs::relative(e.path(), root).string()] = test::read_text(e.path().string());
  }
  return out;
}

TEST(JobRun, ShardedRunsTogetherEqualAnUnshardedRun) {
  test::ScratchDir d("shards");
  const std::string job = write_job(d.path());
  test::RunResult r =
      test::run_hv("run -q " + job + " --set out=" + d / "whole" + " --summary " + d / "sum.json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto whole = tree(d / "whole");
  EXPECT_EQ(whole.size(), 12u * 2 + 12u * 2 + 12u + 2)
      << "cam1 + orbit (exr, png) + ply per frame, xt (exr, png)";
  for (int i = 0; i < 3; ++i) {
    r = test::run_hv("run -q " + job + " --shard " + std::to_string(i) +
                     "/3 --set out=" + d / "sharded");
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  EXPECT_EQ(tree(d / "sharded"), whole);
}

// The store records the capture rig at ingest: a job without job.capture renders from a
// capture camera, with view-dependent texturing, exactly as with it.
TEST(JobRun, CaptureCamerasComeFromTheStoreWhenTheJobNamesNoCapture) {
  test::ScratchDir d("rig");
  auto job = [&](bool capture) {
    const std::string path = d / (capture ? "with.toml" : "without.toml");
    test::write_text(
        path,
        "[job]\nstore = \"" + synth().store + "\"\n" +
            (capture ? "capture = \"" + synth().capture.path + "\"\n" : std::string()) +
            "frames = [2, 3]\n\n[[step]]\nop = \"ops.slice\"\n\n[[step]]\nop = \"render.splat\"\n"
            "camera = \"cam1\"\nexr = false\noutput = \"" +
            d / (capture ? "with" : "without") + "/f-{frame}\"\n");
    return path;
  };
  test::RunResult r = test::run_hv("run -q " + job(true));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::run_hv("run -q " + job(false));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* f : {"/f-2.png", "/f-3.png"}) {
    const std::string a = test::read_text(d / "with" + f), b = test::read_text(d / "without" + f);
    EXPECT_GT(a.size(), 1000u);
    EXPECT_EQ(a, b) << f;
  }
  r = test::run_hv("info " + synth().store);
  EXPECT_NE(r.output.find("cameras:"), std::string::npos) << r.output;
  // A capture whose cameras declare a depth_error (the renderer spreads samples by it):
  // the rig carries it too, so the store renders the same without the manifest, and not
  // as the capture without depth_error does.
  Capture cap;
  ASSERT_TRUE(load_capture(synth().capture.path, &cap).is_ok());
  for (CaptureCamera& cc : cap.cameras) cc.camera.depth_error = 0.03;
  const std::string manifest = synth().capture.dir + "/capture-depth-error.toml";
  test::write_text(manifest, capture_to_toml(cap));
  const std::string store = d / "err.hv";
  r = test::run_hv("ingest -q " + manifest + " " + store);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (bool with : {true, false}) {
    const std::string path = d / (with ? "err-with.toml" : "err-without.toml");
    test::write_text(path, "[job]\nstore = \"" + store + "\"\n" +
                               (with ? "capture = \"" + manifest + "\"\n" : std::string()) +
                               "frames = [2, 2]\n\n[[step]]\nop = \"ops.slice\"\n\n[[step]]\nop = "
                               "\"render.splat\"\ncamera = \"cam1\"\nexr = false\noutput = \"" +
                               d / (with ? "err-with" : "err-without") + "/f-{frame}\"\n");
    r = test::run_hv("run -q " + path);
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  const std::string with_err = test::read_text(d / "err-with/f-2.png");
  EXPECT_EQ(with_err, test::read_text(d / "err-without/f-2.png"));
  EXPECT_NE(with_err, test::read_text(d / "with/f-2.png")) << "depth_error changes the render";
}

TEST(JobRun, KillNineThenResumeRedoesOnlyTheRestBitIdentically) {
  test::ScratchDir d("jobresume");
  const std::string job = write_job(d.path());
  test::RunResult r = test::run_hv("run -q " + job + " --set out=" + d / "clean" + " --journal " +
                                   d / "clean.journal");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto clean = tree(d / "clean");

  const std::string journal = d / "killed.journal";
  const pid_t pid = test::spawn_hv(
      {"run", "-q", "--threads", "1", job, "--set", "out=" + d / "killed", "--journal", journal});
  ASSERT_GT(pid, 0);
  auto lines = [&] {
    const std::string t = test::read_text(journal);
    return static_cast<long>(std::count(t.begin(), t.end(), '\n')) -
           2;  // minus the run and fingerprint lines
  };
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (lines() < 10 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the job finished before it could be killed";
  const long done = lines();
  std::printf("[ figures  ] killed after %ld of 37 outputs\n", done);
  ASSERT_LT(done, 37);
  r = test::run_hv("run " + job + " --resume --set out=" + d / "killed" + " --journal " + journal +
                   " --summary " + d / "sum.json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string sum = test::read_text(d / "sum.json");
  EXPECT_NE(sum.find("\"units_skipped\": " + std::to_string(done)), std::string::npos) << sum;
  auto got = tree(d / "killed");
  for (auto it = got.begin();
       it != got.end();) {  // a temp file a killed writer left is not an output
    it = it->first.find(".tmp") != std::string::npos ? got.erase(it) : std::next(it);
  }
  EXPECT_EQ(got, clean);
}

// Golden images: a fixed job on fixed synthetic footage, compared with the references in
// tests/render/ref/ (mean absolute difference per channel, tolerance 1 level).
TEST(JobRun, GoldenImagesMatchTheReferences) {
  test::ScratchDir d("golden");
  const std::string job = write_job(d.path());
  test::RunResult r = test::run_hv("run -q " + job + " --set out=" + d / "out");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string ref = std::string(HV_SOURCE_DIR) + "/tests/render/ref";
  for (const char* name : {"cam1/f-004.png", "orbit/f-011.png", "xt.png"}) {
    const std::string got = d / ("out/" + std::string(name));
    std::string flat = name;
    std::replace(flat.begin(), flat.end(), '/', '-');
    const std::string want = ref + "/" + flat;
    if (std::getenv("HV_UPDATE_GOLDEN"))
      fs::copy_file(got, want, fs::copy_options::overwrite_existing);
    int wa = 0, wb = 0;
    const auto pa = rgba8(got, &wa), pb = rgba8(want, &wb);
    ASSERT_FALSE(pb.empty()) << want
                             << " (regenerate with HV_UPDATE_GOLDEN=1 after checking the image)";
    ASSERT_EQ(wa, wb);
    ASSERT_EQ(pa.size(), pb.size());
    EXPECT_LE(mean_abs_diff(pa, pb), 1.0) << name;
  }
}

TEST(JobRun, BadJobsAndSmallBudgetsFailClearly) {
  test::ScratchDir d("jobbad");
  const std::string job = write_job(d.path());
  test::RunResult r = test::run_hv("run -q " + job + " --mem 1M --set out=" + d / "o");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("raise --mem"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(d / "o/cam1")) << "refused before any output";
  r = test::run_hv("run -q " + job);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("unknown variable '${out}'"), std::string::npos) << r.output;
  std::string text = test::read_text(job);
  text.replace(text.find("camera = \"cam1\""), 15, "camera = \"cam9\"");
  test::write_text(job, text);
  r = test::run_hv("run -q " + job + " --set out=" + d / "o");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("job.toml:11:10"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("no camera 'cam9'"), std::string::npos) << r.output;
  text.replace(text.find("camera = \"cam9\""), 15,
               "camera = \"matrix\"\nK = [0, 0, 0, 0, 0, 0, 0, 0, 1]");
  test::write_text(job, text);
  r = test::run_hv("run -q " + job + " --set out=" + d / "o");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("option 'K'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("singular"), std::string::npos) << r.output;
  // A non-rotation pose is named by its own option, not by K.
  text.replace(text.find("K = [0, 0, 0, 0, 0, 0, 0, 0, 1]"), 31,
               "K = [100, 0, 48, 0, 100, 36, 0, 0, 1]\nworld_to_camera = [2, 0, 0, 0, 0, 1, 0, 0, "
               "0, 0, 1, 0]");
  test::write_text(job, text);
  r = test::run_hv("run -q " + job + " --set out=" + d / "o");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("option 'world_to_camera'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("not a rotation"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(d / "o")) << "refused before any output";
}

TEST(JobRun, VideoPathsWithQuotesDollarsAndPercentsNeedNoShell) {
  if (std::system("ffmpeg -version >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "ffmpeg is not installed";
  test::ScratchDir d("jobvideo");
  const std::string out = d / "it's $HOME 100%";
  const std::string job = d / "v.toml";
  test::write_text(job, "[job]\nstore = \"" + synth().store +
                            "\"\nframes = [0, 2]\n\n[[step]]\nop = \"ops.slice\"\n\n"
                            "[[step]]\nop = \"render.splat\"\ncamera = \"orbit\"\nwidth = "
                            "64\nheight = 48\nexr = false\n"
                            "video = true\noutput = \"" +
                            out + "/f-{frame:03}\"\n");
  const test::RunResult r = test::run_hv("run -q " + job);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::exists(out + "/f-002.png"));
  ASSERT_TRUE(fs::exists(out + "/f.mp4")) << r.output;
  EXPECT_GT(fs::file_size(out + "/f.mp4"), 1000u);
}

TEST(JobRun, TheMp4IsTaggedBt709AndDecodesToItsFrames) {
  if (std::system("ffmpeg -version >/dev/null 2>&1 && ffprobe -version >/dev/null 2>&1") != 0) {
    GTEST_SKIP() << "ffmpeg is not installed";
  }
  test::ScratchDir d("jobmp4");
  const std::string job = d / "v.toml";
  test::write_text(job, "[job]\nstore = \"" + synth().store +
                            "\"\nframes = [0, 1]\n\n[[step]]\nop = \"ops.slice\"\n\n"
                            "[[step]]\nop = \"render.splat\"\ncamera = \"cam1\"\nexr = false\n"
                            "video = true\noutput = \"" +
                            d / "f-{frame:03}" + "\"\n");
  test::RunResult r = test::run_hv("run -q " + job);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ASSERT_TRUE(fs::exists(d / "f.mp4")) << r.output;
  const std::string probe = d / "probe.txt";
  ASSERT_EQ(
      std::system(
          ("ffprobe -v error -select_streams v:0 -show_entries "
           "stream=color_space,color_primaries,color_transfer,color_range -of default=nw=1 '" +
           d / "f.mp4" + "' > '" + probe + "'")
              .c_str()),
      0);
  const std::string tags = test::read_text(probe);
  for (const char* t : {"color_space=bt709", "color_primaries=bt709", "color_transfer=iec61966-2-1",
                        "color_range=tv"}) {
    EXPECT_NE(tags.find(t), std::string::npos) << t << " in " << tags;
  }
  // Decoded by ffmpeg (which reads the tags), frame 0 is the PNG to within the codec's loss.
  ASSERT_EQ(std::system(("ffmpeg -v error -y -i '" + d / "f.mp4" + "' -frames:v 1 -pix_fmt rgba '" +
                         d / "back.png" + "'")
                            .c_str()),
            0);
  const auto png = rgba8(d / "f-000.png");
  const auto back = rgba8(d / "back.png");
  ASSERT_FALSE(png.empty());
  ASSERT_EQ(png.size(), back.size());
  double diff = 0;
  int n = 0;
  for (size_t i = 0; i < png.size(); i += 4) {
    if (png[i + 3] != 255) continue;
    for (int c = 0; c < 3; ++c) diff += std::abs(int(png[i + c]) - int(back[i + c]));
    n += 3;
  }
  // At the default crf 18 on these 160 x 120 frames: 3.39 levels, mostly chroma
  // subsampling at edges. (By hand, on a frame of the shot encoded losslessly: 2.3 levels
  // decoded as tagged, 3.1 decoded as BT.601.)
  std::printf("mp4 frame 0 against its PNG: mean difference %.2f levels\n", diff / n);
  EXPECT_LT(diff / n, 4.0);
}

// render.splat's display keys: the PNG through an OpenColorIO display and view. A view
// that is the sRGB curve gives the default PNG; a 1.6-gamma view gives the EXR's linear
// colour to the power 1/1.6, to the level. An unknown display is named with the
// config's displays before anything is written.
// png_compression reaches the PNG writer: 'fast' (the default) and 'small' hold the same
// pixels, and their zlib streams say how they were made (the header's FLEVEL: 0 for
// zlib's run-length strategy, 2 for level 6).
TEST(JobRun, PngCompressionsHoldTheSamePixels) {
  test::ScratchDir d("jobpngz");
  auto render = [&](const std::string& out, const std::string& keys) {
    return "[[step]]\nop = \"render.splat\"\ncamera = \"cam1\"\nexr = false\n" + keys +
           "output = \"" + d / out + "\"\n\n";
  };
  test::write_text(d / "j.toml", "[job]\nstore = \"" + synth().store +
                                     "\"\nframes = [0, 0]\n\n[[step]]\nop = \"ops.slice\"\n\n" +
                                     render("fast", "") +
                                     render("small", "png_compression = \"small\"\n"));
  test::RunResult r = test::run_hv("run -q " + d / "j.toml");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(rgba8(d / "fast.png"), rgba8(d / "small.png"));
  // The first IDAT chunk's data starts with the zlib header (0x78, then FLEVEL in bits 6-7).
  auto zlib_header = [](const std::string& path) {
    const std::string png = test::read_text(path);
    const size_t at = png.find("IDAT");
    return at == std::string::npos || at + 6 > png.size() ? -1 : static_cast<uint8_t>(png[at + 5]);
  };
  EXPECT_EQ(zlib_header(d / "fast.png"), 0x01) << "Z_RLE";
  EXPECT_EQ(zlib_header(d / "small.png"), 0x9c) << "level 6";
  std::printf("[ figures  ] cam1 PNG: fast %ju bytes, small %ju bytes\n",
              static_cast<uintmax_t>(fs::file_size(d / "fast.png")),
              static_cast<uintmax_t>(fs::file_size(d / "small.png")));
}

// exr_compression reaches the EXR writer: the frame says its compression and holds the
// same floats as the default zip's.
TEST(JobRun, ExrCompressionReachesTheFrame) {
  test::ScratchDir d("jobexrz");
  auto render = [&](const std::string& out, const std::string& keys) {
    return "[[step]]\nop = \"render.splat\"\ncamera = \"cam1\"\npng = false\n" + keys +
           "output = \"" + d / out + "\"\n\n";
  };
  test::write_text(d / "j.toml", "[job]\nstore = \"" + synth().store +
                                     "\"\nframes = [0, 0]\n\n[[step]]\nop = \"ops.slice\"\n\n" +
                                     render("zip", "") +
                                     render("rle", "exr_compression = \"rle\"\n"));
  test::RunResult r = test::run_hv("run -q " + d / "j.toml");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::vector<float> px[2];
  const char* names[2] = {"zip", "rle"};
  for (int k = 0; k < 2; ++k) {
    auto in = OIIO::ImageInput::open(d / (std::string(names[k]) + ".exr"));
    ASSERT_TRUE(in) << names[k];
    EXPECT_EQ(in->spec().get_string_attribute("compression"), names[k]);
    px[k].resize(in->spec().image_pixels() * in->spec().nchannels);
    ASSERT_TRUE(in->read_image(0, 0, 0, in->spec().nchannels, OIIO::TypeDesc::FLOAT, px[k].data()));
  }
  EXPECT_GT(px[0].size(), 0u);
  EXPECT_EQ(px[0], px[1]);
  EXPECT_NE(test::read_text(d / "zip.exr"), test::read_text(d / "rle.exr"));
}

TEST(JobRun, PngFramesThroughAnOpenColorIoDisplay) {
  test::ScratchDir d("jobdisplay");
  test::write_text(
      d / "studio.ocio",
      test::ocio_config({{"Standard", "srgb_texture"}, {"Gamma 1.6", "gamma16"}},
                        {{"gamma16", "to_scene_reference: !<ExponentTransform> {value: 1.6}"},
                         {"srgb_texture", test::kOcioSrgbCurve}}));

  auto render = [&](const std::string& out, const std::string& keys) {
    return "[[step]]\nop = \"render.splat\"\ncamera = \"cam1\"\n" + keys + "output = \"" + d / out +
           "\"\n\n";
  };
  const std::string cfg = "ocio_config = \"" + d / "studio.ocio" + "\"\n";
  test::write_text(
      d / "j.toml",
      "[job]\nstore = \"" + synth().store +
          "\"\nframes = [0, 0]\n\n[[step]]\nop = \"ops.slice\"\n\n" + render("a", "") +
          render("b", "exr = false\ndisplay = \"sRGB\"\nview = \"Standard\"\n" + cfg) +
          render("c", "exr = false\ndisplay = \"sRGB\"\nview = \"Gamma 1.6\"\n" + cfg));
  test::RunResult r = test::run_hv("run -q " + d / "j.toml");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto a = rgba8(d / "a.png"), b = rgba8(d / "b.png"), c = rgba8(d / "c.png");
  auto in = OIIO::ImageInput::open(d / "a.exr");
  ASSERT_TRUE(in);
  std::vector<float> lin(in->spec().image_pixels() * 4);
  ASSERT_TRUE(in->read_image(0, 0, 0, 4, OIIO::TypeDesc::FLOAT, lin.data()));
  ASSERT_EQ(a.size(), lin.size());
  ASSERT_EQ(b.size(), a.size());
  ASSERT_EQ(c.size(), a.size());
  int worst_b = 0, worst_c = 0, covered = 0, most_moved = 0;
  double moved = 0;
  for (size_t i = 0; i < a.size(); i += 4) {
    if (a[i + 3] != 255) continue;
    ++covered;
    for (int k = 0; k < 3; ++k) {
      const int want = static_cast<int>(
          std::lround(std::clamp(std::pow(lin[i + k] / lin[i + 3], 1 / 1.6f), 0.0f, 1.0f) * 255));
      worst_b = std::max(worst_b, std::abs(int(b[i + k]) - int(a[i + k])));
      worst_c = std::max(worst_c, std::abs(int(c[i + k]) - want));
      moved += std::abs(int(c[i + k]) - int(a[i + k]));
      most_moved = std::max(most_moved, std::abs(int(c[i + k]) - int(a[i + k])));
    }
  }
  std::printf(
      "[ figures  ] display sRGB / Standard: at most %d level(s) from the default PNG; Gamma 1.6: "
      "at most %d "
      "from the EXR's colour^(1/1.6), %.2f levels from the sRGB PNG on average, %d at most (%d "
      "covered pixels)\n",
      worst_b, worst_c, moved / (3.0 * covered), most_moved, covered);
  ASSERT_GT(covered, 1000);
  EXPECT_LE(worst_b, 1);
  EXPECT_LE(worst_c, 1);
  EXPECT_GT(moved / (3.0 * covered), 5.0) << "the gamma view is not the sRGB curve";

  test::write_text(d / "bad.toml", "[job]\nstore = \"" + synth().store +
                                       "\"\nframes = [0, 0]\n\n[[step]]\nop = \"ops.slice\"\n\n" +
                                       render("x", "display = \"P3\"\n" + cfg));
  r = test::run_hv("run -q " + d / "bad.toml");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("bad.toml:"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("display"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("'P3'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("has the displays: sRGB"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(d / "x.png"));
  EXPECT_FALSE(fs::exists(d / "x.exr")) << "refused before any output";
  test::write_text(d / "view.toml", "[job]\nstore = \"" + synth().store +
                                        "\"\n\n[[step]]\nop = \"ops.slice\"\n\n" +
                                        render("y", "view = \"Standard\"\n"));
  r = test::run_hv("run -q " + d / "view.toml");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("only means something with a display"), std::string::npos) << r.output;
}

TEST(JobRun, StudioFramePatternsAreFrameFields) {
  // Nuke's ####, printf's %04d and Houdini's $F4 name frames as {frame:04} does; a '%'
  // or '$' that is none of them is a character (here: one output for three frames).
  test::ScratchDir d("jobpatterns");
  std::string steps;
  for (const char* out : {"a-####", "b-%04d", "c.$F4", "d-%d"}) {
    steps +=
        "[[step]]\nop = \"render.splat\"\ncamera = \"cam1\"\nexr = false\nwidth = 32\nheight = 24\n"
        "output = \"" +
        d / out + "\"\n\n";
  }
  test::write_text(d / "p.toml", "[job]\nstore = \"" + synth().store +
                                     "\"\nframes = [0, 2]\n\n"
                                     "[[step]]\nop = \"ops.slice\"\n\n" +
                                     steps);
  test::RunResult r = test::run_hv("run -q " + d / "p.toml");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* f : {"a-0002.png", "b-0002.png", "c.0002.png", "d-2.png", "a-0000.png"}) {
    EXPECT_TRUE(fs::exists(d / f)) << f;
  }
  test::write_text(d / "q.toml",
                   "[job]\nstore = \"" + synth().store +
                       "\"\nframes = [0, 2]\n\n"
                       "[[step]]\nop = \"ops.slice\"\n\n[[step]]\nop = \"render.splat\"\n"
                       "camera = \"cam1\"\noutput = \"" +
                       d / "$FOO-100%" + "\"\n");
  r = test::run_hv("run -q " + d / "q.toml");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("has no {frame} field"), std::string::npos) << r.output;
}

TEST(JobRun, FramesAndOutputsThatCannotWorkAreRefusedBeforeAnythingRuns) {
  test::ScratchDir d("jobframes");
  const std::string job = d / "f.toml";
  auto run = [&](const std::string& frames, const std::string& output,
                 const std::string& extra = "") {
    test::write_text(
        job,
        "[job]\nstore = \"" + synth().store + "\"\n" + frames +
            "\n\n[[step]]\nop = \"ops.slice\"\n\n[[step]]\nop = \"export.points\"\noutput = \"" +
            d / output + "\"\n" + extra);
    return test::run_hv("run -q " + job);
  };
  test::RunResult r = run("frames = [0, 99]", "p-{frame}.ply");  // the store holds 0..11
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(
      r.output.find("f.toml:3:10: job.frames [0, 99] reaches beyond the store's frames 0..11"),
      std::string::npos)
      << r.output;
  r = run("frames = [0, 3]", "points.ply");  // four outputs, one name
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("option 'output'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("no {frame} field"), std::string::npos) << r.output;
  r = run("frames = [2, 2]", "points.ply");  // one frame: one name is fine
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::exists(d / "points.ply"));
  r = run("frames = [0, 1]", "p-{frame:99999}.ply");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("bad frame field '{frame:99999}'"), std::string::npos) << r.output;
  r = run("frames = [0, 1]", "p-{frame}.drc", "format = \"drc\"\nselection = \"nothing\"\n");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("no selection 'nothing'"), std::string::npos) << r.output;
  r = run("frames = [0, 0]", "p.ply",
          "[[step]]\nop = \"render.splat\"\ncamera = \"orbit\"\nwidth = -5\noutput = \"x\"\n");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find(
                "option 'width': must be 0 (the capture camera's) or 1 to 16384 pixels, not -5"),
            std::string::npos)
      << r.output;
  r = test::run_hv("run -q " + job + " --set outt=x");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("--set outt: " + job + " has no variable 'outt'"), std::string::npos)
      << r.output;
}

TEST(JobRun, AMatrixCameraEqualsTheCaptureCameraItCopies) {
  test::ScratchDir d("jobmatrix");
  const Camera& c = synth().capture.cameras[2].camera;
  std::string k, p;
  for (int i = 0; i < 9; ++i) k += (i ? ", " : "") + std::to_string(c.K(i / 3, i % 3));
  for (int i = 0; i < 12; ++i)
    p += (i ? ", " : "") + std::to_string(i % 4 == 3 ? c.t(i / 4) : c.R(i / 4, i % 4));
  const std::string job = d / "m.toml";
  test::write_text(
      job,
      "[job]\nstore = \"" + synth().store + "\"\ncapture = \"" + synth().capture.path +
          "\"\nframes = [3, 3]\n\n[[step]]\nop = \"ops.slice\"\n\n[[step]]\nop = \"render.splat\"\n"
          "camera = \"cam2\"\nexr = false\noutput = \"" +
          d / "a" +
          "\"\n\n[[step]]\nop = \"render.splat\"\n"
          "camera = \"matrix\"\nwidth = " +
          std::to_string(c.width) + "\nheight = " + std::to_string(c.height) + "\nK = [" + k +
          "]\nworld_to_camera = [" + p + "]\nexr = false\nview_dependent = false\noutput = \"" +
          d / "b" + "\"\n");
  test::RunResult r = test::run_hv("run -q " + job);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // The only differences: view-dependent weights (on for cam2) and printing K to 6 digits.
  const auto pa = rgba8(d / "a.png"), pb = rgba8(d / "b.png");
  ASSERT_FALSE(pa.empty());
  ASSERT_EQ(pa.size(), pb.size());
  EXPECT_LT(mean_abs_diff(pa, pb), 3.0);
}

// The 3D paintbrush through a job: the sphere centre comes from the rendered z-buffer
// under the stroke, so brushing the figure selects (almost only) the figure; a cutout
// render then shows nothing else.
TEST(JobSelect, BrushOnTheFigureSelectsTheFigureAndTheCutoutShowsOnlyIt) {
  test::ScratchDir d("jobbrush");
  fs::copy(synth().store, d / "store", fs::copy_options::recursive);
  // A pixel of cam0 at frame 4 that sees the figure's middle (from the ground-truth ids).
  FrameImages img;
  ASSERT_TRUE(load_camera_frame(synth().capture, 0, 4, &img).is_ok());
  double su = 0, sv = 0;
  size_t n = 0;
  for (size_t i = 0; i < img.ids.size(); ++i) {
    if (img.ids[i] == kSynthFigure) {
      su += i % img.width;
      sv += i / img.width;
      ++n;
    }
  }
  ASSERT_GT(n, 20u);
  const int u = static_cast<int>(su / n), v = static_cast<int>(sv / n);
  ASSERT_EQ(img.ids[static_cast<size_t>(v) * img.width + u], kSynthFigure)
      << "the blob's centre is on the figure";
  for (const char* depth : {"nearest", "median"}) {
    const std::string job = d / (std::string(depth) + ".toml");
    test::write_text(
        job,
        "[job]\nstore = \"" + d / "store" + "\"\ncapture = \"" + synth().capture.path +
            "\"\nframes = [4, 4]\n\n[[step]]\nop = \"ops.select\"\nname = \"fig\"\ntool = "
            "\"brush\"\n"
            "camera = \"cam0\"\nframe = 4\nradius = 0.15\ndepth = \"" +
            depth + "\"\nstroke = [" + std::to_string(u) + ", " + std::to_string(v) +
            "]\n\n[[step]]\nop = \"ops.slice\"\n\n"
            "[[step]]\nop = \"render.splat\"\ncamera = \"cam0\"\nselection = \"fig\"\nexr = false\n"
            "output = \"" +
            d / ("cut-" + std::string(depth)) + "\"\n");
    test::RunResult r = test::run_hv("run -q " + job);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    std::unique_ptr<Store> s;
    ASSERT_TRUE(Store::open(Env::posix(), d / "store", OpenMode::kReadOnly, 64 << 20, &s).is_ok());
    uint32_t mask = 0;
    ASSERT_TRUE(selection_mask(*s, "fig", &mask).is_ok());
    std::vector<Hypersurfel> f4;
    ASSERT_TRUE(read_slice_surfels(*s, Hyperslice::time_range(4, 4, 25), &f4, nullptr).is_ok());
    size_t sel = 0, fig = 0;
    for (const Hypersurfel& h : f4) {
      if (!(h.selection & mask)) continue;
      ++sel;
      fig += h.label == kSynthFigure;
    }
    std::printf("[ figures  ] brush (%s depth): %zu samples selected, %.1f%% on the figure\n",
                depth, sel, 100.0 * fig / sel);
    EXPECT_GT(sel, 30u);
    EXPECT_GT(double(fig) / sel, 0.9);
    const auto px = rgba8(d / ("cut-" + std::string(depth) + ".png"));
    ASSERT_FALSE(px.empty());
    size_t opaque = 0;
    for (size_t i = 0; i < px.size() / 4; ++i) opaque += px[4 * i + 3] > 128;
    EXPECT_GT(opaque, 10u) << "the cutout shows the brushed part";
    EXPECT_LT(opaque, n) << "and not more than the figure covers";
  }
}

TEST(JobSelect, BadStrokesAndSelectionsAreNamed) {
  test::ScratchDir d("jobselbad");
  fs::copy(synth().store, d / "store", fs::copy_options::recursive);
  const std::string job = d / "j.toml";
  // A copy of the capture whose cam0 looks straight up from 10 m: its strokes hit nothing.
  std::string cap = test::read_text(synth().capture.path);
  const size_t w2c = cap.find("world_to_camera = ");
  cap.replace(
      w2c, cap.find('\n', w2c) - w2c,
      "world_to_camera = [[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0], [0.0, 1.0, 0.0, -10.0]]");
  test::write_text(d / "sky.toml", cap);
  auto run = [&](const std::string& select, const std::string& render_sel,
                 std::string capture = "") {
    if (capture.empty()) capture = synth().capture.path;
    test::write_text(job, "[job]\nstore = \"" + d / "store" + "\"\ncapture = \"" + capture +
                              "\"\n\n" + select +
                              "\n[[step]]\nop = \"ops.slice\"\n\n[[step]]\nop = \"render.splat\"\n"
                              "camera = \"cam0\"\n" +
                              render_sel + "output = \"" + d / "o-{frame}" + "\"\n");
    return test::run_hv("run -q " + job);
  };
  auto r =
      run("[[step]]\nop = \"ops.select\"\nname = \"a\"\ntool = \"brush\"\ncamera = "
          "\"cam0\"\nstroke = [500, 10]\n",
          "");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("option 'stroke': point (500.000000, 10.000000) is outside cam0"),
            std::string::npos)
      << r.output;
  r =
      run("[[step]]\nop = \"ops.select\"\nname = \"a\"\ntool = \"brush\"\ncamera = \"cam0\"\nframe "
          "= 0\nstroke = [40, 30]\n",
          "", d / "sky.toml");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("hits no surface"), std::string::npos) << r.output;
  r =
      run("[[step]]\nop = \"ops.select\"\nname = \"a\"\ntool = \"brush\"\ncamera = \"cam0\"\nframe "
          "= 50\nstroke = [5, 5]\n",
          "");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("option 'frame': frame 50 is not in the store"), std::string::npos)
      << r.output;
  r =
      run("[[step]]\nop = \"ops.select\"\nname = \"a\"\ntool = \"lasso\"\ncamera = "
          "\"cam0\"\npolygon = [1, 1, 5, 5]\n",
          "");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("at least 3 points"), std::string::npos) << r.output;
  r = run("", "selection = \"ghost\"\n");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("no selection 'ghost'"), std::string::npos) << r.output;
  std::unique_ptr<Store> s;
  ASSERT_TRUE(Store::open(Env::posix(), d / "store", OpenMode::kReadOnly, 1 << 20, &s).is_ok());
  EXPECT_TRUE(s->selections().empty()) << "failed selection steps leave no selection behind";
}

TEST(JobSelect, GraphCutStepWritesTheObjectSelection) {
  test::ScratchDir d("jobgc");
  fs::copy(synth().store, d / "store", fs::copy_options::recursive);
  std::unique_ptr<Store> s;
  ASSERT_TRUE(Store::open(Env::posix(), d / "store", OpenMode::kReadOnly, 64 << 20, &s).is_ok());
  // Strokes from ground truth: the figure's centroid at frames 2 and 5, the floor beside it.
  Eigen::Vector3d lo(1e9, 1e9, 1e9), hi(-1e9, -1e9, -1e9);
  std::string object, background;
  for (int f : {2, 5}) {
    std::vector<Hypersurfel> fs;
    ASSERT_TRUE(read_slice_surfels(*s, Hyperslice::time_range(f, f, 25), &fs, nullptr).is_ok());
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    int n = 0;
    for (const Hypersurfel& h : fs) {
      if (h.label != kSynthFigure) continue;
      const Eigen::Vector3d p(h.position[0], h.position[1], h.position[2]);
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
      c += p;
      ++n;
    }
    c /= n;
    object += (object.empty() ? "" : ", ") + std::to_string(c.x()) + ", " + std::to_string(c.y()) +
              ", " + std::to_string(c.z()) + ", " + std::to_string(f);
    background += (background.empty() ? "" : ", ") + std::to_string(c.x() + 0.25) + ", 0.0, " +
                  std::to_string(c.z()) + ", " + std::to_string(f);
  }
  s.reset();
  lo -= Eigen::Vector3d::Constant(0.3);
  hi += Eigen::Vector3d::Constant(0.3);
  const std::string job = d / "gc.toml";
  test::write_text(
      job, "[job]\nstore = \"" + d / "store" +
               "\"\nframes = [0, 7]\n\n[[step]]\nop = \"ops.select.graphcut\"\n"
               "name = \"figure\"\nradius = 0.12\nr_intra = 0.06\nr_inter = 0.1\nroi = [" +
               std::to_string(lo.x()) + ", " + std::to_string(lo.y()) + ", " +
               std::to_string(lo.z()) + ", " + std::to_string(hi.x()) + ", " +
               std::to_string(hi.y()) + ", " + std::to_string(hi.z()) + "]\nobject = [" + object +
               "]\nbackground = [" + background + "]\n");
  // Replayed from the job file, at 1 and at 2 threads, on two copies: bit-identical.
  fs::copy(d / "store", d / "store2", fs::copy_options::recursive);
  test::RunResult r = test::run_hv("run -q --threads 1 " + job);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::string text2 = test::read_text(job);
  text2.replace(text2.find(d / "store"), (d / "store").size(), d / "store2");
  test::write_text(d / "gc2.toml", text2);
  r = test::run_hv("run -q --threads 2 " + d / "gc2.toml");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(test::store_digest(d / "store"), test::store_digest(d / "store2"));
  ASSERT_TRUE(Store::open(Env::posix(), d / "store", OpenMode::kReadOnly, 64 << 20, &s).is_ok());
  uint32_t mask = 0;
  ASSERT_TRUE(selection_mask(*s, "figure", &mask).is_ok());
  size_t sel = 0, fig_sel = 0, fig = 0;
  for (int f = 0; f <= 7; ++f) {
    std::vector<Hypersurfel> fs;
    ASSERT_TRUE(read_slice_surfels(*s, Hyperslice::time_range(f, f, 25), &fs, nullptr).is_ok());
    for (const Hypersurfel& h : fs) {
      const bool in = (h.selection & mask) != 0, truth = h.label == kSynthFigure;
      sel += in;
      fig_sel += in && truth;
      fig += truth;
    }
  }
  std::printf("[ figures  ] graph-cut job on 96x72 footage: precision %.3f, recall %.3f\n",
              double(fig_sel) / sel, double(fig_sel) / fig);
  EXPECT_GT(double(fig_sel) / sel, 0.9);
  // The quality figure is tests/ops/graphcut_test.cpp's (320x240); this footage is 96x72
  // and the strokes are two dabs, so only the wiring and a sane result are checked here.
  EXPECT_GT(double(fig_sel) / fig, 0.5);
  // Bad strokes name the step's option.
  std::string text = test::read_text(job);
  text.replace(text.find("object = ["), 10, "object = [50, 50, 50, 0, ");
  text.replace(text.find("object = [50, 50, 50, 0, "),
               std::string("object = [50, 50, 50, 0, ").size(),
               "object = [50, 50, 50, 0]\nxobject = [");
  const size_t x = text.find("xobject");
  text.erase(x, text.find('\n', x) - x + 1);
  test::write_text(job, text);
  r = test::run_hv("run -q " + job);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("option 'object': no object stroke touches a sample"), std::string::npos)
      << r.output;
}

// Screen-space input for the cut, as a user gives it: a marquee ROI and strokes painted in
// cam1's image, placed here from cam1's ground-truth id images.
TEST(JobSelect, GraphCutFromAMarqueeAndScreenStrokes) {
  static test::SynthStore* scene = new test::SynthStore(test::small_synth(8));
  test::ScratchDir d("jobgcscreen");
  fs::copy(scene->store, d / "store", fs::copy_options::recursive);
  const Capture& cap = scene->capture;
  int x0 = 1 << 20, y0 = 1 << 20, x1 = -1, y1 = -1;
  std::string object, background;
  auto add = [](std::string* list, int x, int y, int f) {
    *list += (list->empty() ? "" : ", ") + std::to_string(x) + ", " + std::to_string(y) + ", " +
             std::to_string(f);
  };
  for (int f = 0; f < 8; ++f) {
    FrameImages img;
    ASSERT_TRUE(load_camera_frame(cap, 1, f, &img).is_ok());
    const int w = img.width;
    auto id = [&](int x, int y) { return img.ids[static_cast<size_t>(y) * w + x]; };
    int fx0 = w, fx1 = -1, fy0 = img.height, fy1 = -1;
    for (int y = 0; y < img.height; ++y) {
      for (int x = 0; x < w; ++x) {
        if (id(x, y) != kSynthFigure) continue;
        fx0 = std::min(fx0, x), fx1 = std::max(fx1, x), fy0 = std::min(fy0, y),
        fy1 = std::max(fy1, y);
      }
    }
    ASSERT_GE(fx1, 0) << "the figure is in cam1's view at frame " << f;
    x0 = std::min(x0, fx0), x1 = std::max(x1, fx1), y0 = std::min(y0, fy0), y1 = std::max(y1, fy1);
    if (f != 0 && f != 7) continue;
    // Object: down the figure's middle. Background: the floor at its feet, the wall beside it.
    const int cx = (fx0 + fx1) / 2;
    for (double t : {0.2, 0.5, 0.8}) {
      const int y = fy0 + static_cast<int>(t * (fy1 - fy0));
      for (int dx = 0; dx < w; ++dx) {
        const int x = cx + (dx % 2 ? -(dx + 1) / 2 : dx / 2);
        if (x >= 0 && x < w && id(x, y) == kSynthFigure) {
          add(&object, x, y, f);
          break;
        }
      }
    }
    // Background: every 8th pixel around the figure (Fig. 6: what the marquee takes in
    // besides the object needs blue paint), at least 4 px off its silhouette.
    for (int y = std::max(0, fy0 - 10); y <= std::min(img.height - 1, fy1 + 10); y += 8) {
      for (int x = std::max(0, fx0 - 10); x <= std::min(w - 1, fx1 + 10); x += 8) {
        bool near = false;
        for (int dy = -4; dy <= 4 && !near; ++dy) {
          for (int dx = -4; dx <= 4 && !near; ++dx) {
            const int u = x + dx, v = y + dy;
            near = u >= 0 && u < w && v >= 0 && v < img.height && id(u, v) == kSynthFigure;
          }
        }
        if (!near && id(x, y) != kSynthNone) add(&background, x, y, f);
      }
    }
  }
  const std::string job = d / "gc.toml";
  const std::string head =
      "[job]\nstore = \"" + d / "store" + "\"\ncapture = \"" + cap.path +
      "\"\nframes = [0, 7]\n\n[[step]]\nop = \"ops.select.graphcut\"\nname = \"figure\"\n"
      "camera = \"cam1\"\nradius = 0.06\ndepth = \"median\"\nr_intra = 0.06\nr_inter = 0.1\n";
  // (At 160x120 samples lie ~3 cm apart on the far wall, beyond the paper's r_I = 2 cm, so
  // the radii grow; and a grazing floor needs the median depth: the nearest one lifts
  // the sphere off it.)
  const std::string roi = "roi_rect = [" + std::to_string(x0 - 6) + ", " + std::to_string(y0 - 6) +
                          ", " + std::to_string(x1 + 6) + ", " + std::to_string(y1 + 6) + "]\n";
  test::write_text(job, head + roi + "object_stroke = [" + object + "]\nbackground_stroke = [" +
                            background + "]\n");
  test::RunResult r = test::run_hv("run -q --summary " + d / "gc.json" + " " + job);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::unique_ptr<Store> s;
  ASSERT_TRUE(Store::open(Env::posix(), d / "store", OpenMode::kReadOnly, 64 << 20, &s).is_ok());
  uint32_t mask = 0;
  ASSERT_TRUE(selection_mask(*s, "figure", &mask).is_ok());
  size_t sel = 0, hit = 0, fig = 0;
  for (int f = 0; f <= 7; ++f) {
    std::vector<Hypersurfel> fs;
    ASSERT_TRUE(
        read_slice_surfels(*s, Hyperslice::time_range(f, f, cap.fps), &fs, nullptr).is_ok());
    for (const Hypersurfel& h : fs) {
      const bool in = (h.selection & mask) != 0, truth = h.label == kSynthFigure;
      sel += in, hit += in && truth, fig += truth;
    }
  }
  const double iou = double(hit) / (sel + fig - hit);
  std::printf(
      "[ figures  ] graph cut from a cam1 marquee and screen strokes (160x120, 8 frames): "
      "precision %.3f, "
      "recall %.3f, IoU %.3f\n",
      double(hit) / sel, double(hit) / fig, iou);
  // All paint is in cam1, so what the marquee takes in behind the figure, hidden from cam1
  // (the wall and the table as cam0 and cam2 see them), gets none: those samples are 70 %
  // of the false positives. The paper's user turns the view and paints them (Fig. 6); a
  // box ROI avoids them (tests/ops/graphcut_test.cpp: IoU 0.998).
  EXPECT_GE(iou, 0.6);
  EXPECT_GE(double(hit) / fig, 0.85);
  // Screen input errors name the option.
  s.reset();
  auto fails = [&](const std::string& body, const std::string& want) {
    test::write_text(job, head + body);
    test::RunResult e = test::run_hv("run -q " + job);
    EXPECT_EQ(e.exit_code, 1) << body;
    EXPECT_NE(e.output.find(want), std::string::npos) << e.output;
  };
  fails(roi + "object_stroke = [500, 10, 0]\nbackground_stroke = [" + background + "]\n",
        "option 'object_stroke': point (500.000000, 10.000000) is outside cam1");
  fails(roi + "object_stroke = [" + object + ", 3]\nbackground_stroke = [" + background + "]\n",
        "option 'object_stroke': strokes are x, y, frame, ... (groups of 3)");
  fails("object_stroke = [" + object + "]\nbackground_stroke = [" + background + "]\n",
        "option 'roi': give the region of interest once");
  fails(roi + "object_stroke = [" + object + "]\n",
        "option 'background': the cut needs background strokes");
  fails(roi + "object_stroke = [10, 10, 50]\nbackground_stroke = [" + background + "]\n",
        "option 'object_stroke': frame 50 is not in the store");
}

}  // namespace
}  // namespace hv

namespace hv {
namespace {

// A 23.976 fps store's MP4 runs at exactly 24000/1001 (not the 2997/125 that the
// rate's decimal text rounds to).
TEST(JobRun, AnNtscRateVideoIsWrittenAtItsExactRate) {
  if (test::run_command("command -v ffprobe").exit_code != 0) GTEST_SKIP() << "no ffprobe";
  SynthOptions o = test::synth_options(2, 64, 48, 3);
  o.fps = 24000.0 / 1001;
  test::SynthStore s(o);
  test::ScratchDir d("ntsc");
  test::write_text(
      d / "j.toml",
      "[job]\nstore = \"" + s.store +
          "\"\n\n[[step]]\nop = \"ops.slice\"\n\n"
          "[[step]]\nop = \"render.splat\"\ncamera = \"cam0\"\nvideo = true\nexr = false\n"
          "output = \"" +
          d / "f-{frame}" + "\"\n");
  test::RunResult r = test::run_hv("run -q " + d / "j.toml");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::run_command(
      "ffprobe -v error -select_streams v -show_entries stream=r_frame_rate -of csv=p=0 '" +
      d / "f.mp4" + "'");
  EXPECT_EQ(r.output, "24000/1001\n") << r.output;
}

}  // namespace
}  // namespace hv
