// Compositing media (composite.image, composite.video; ops/media.h) and shadow mapping
// (render/shadow.h): an image quad seen head-on renders as the image (PSNR against the
// image resampled to that view), a video quad at store frame f shows video frame
// (f - start) at its own rate, an inserted quad under a directional light casts the
// analytic shadow and changes nothing else, and bad media is one clear error that leaves
// the store as it was.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "tests/support/synth_store.h"
#include "tests/support/test_support.h"

namespace hv {
namespace {

namespace OIIO = OIIO_NAMESPACE;

void write_png(const std::string& path, int w, int h,
               const std::function<void(int x, int y, uint8_t* rgb)>& px) {
  std::vector<uint8_t> data(3 * static_cast<size_t>(w) * h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) px(x, y, &data[3 * (static_cast<size_t>(y) * w + x)]);
  }
  auto out = OIIO::ImageOutput::create(path);
  ASSERT_TRUE(out && out->open(path, OIIO::ImageSpec(w, h, 3, OIIO::TypeDesc::UINT8)));
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, data.data()));
  out->close();
}

std::vector<uint8_t> read_rgba8(const std::string& path, int* w, int* h) {
  auto in = OIIO::ImageInput::open(path);
  if (!in) return {};
  *w = in->spec().width;
  *h = in->spec().height;
  std::vector<uint8_t> px(in->spec().image_pixels() * 4);
  if (!in->read_image(0, 0, 0, 4, OIIO::TypeDesc::UINT8, px.data())) return {};
  return px;
}

// The smooth 128x96 test image of the head-on tests.
void write_gradient_png(const std::string& path) {
  write_png(path, 128, 96, [](int x, int y, uint8_t* c) {
    c[0] = static_cast<uint8_t>(20 + 1.6 * x);
    c[1] = static_cast<uint8_t>(30 + 2.0 * y);
    c[2] = static_cast<uint8_t>(128 + 90 * std::sin(x / 20.0) * std::cos(y / 25.0));
  });
}

// PSNR of the 128x96 image `ref_path` against the 160x120 view `got` where it sits at
// offset (16, 12), over its interior (its one-sample rim is matted); *opaque counts
// the interior's fully covered pixels.
double head_on_psnr(const std::vector<uint8_t>& got, const std::string& ref_path, int* opaque,
                    int* pixels) {
  auto in = OIIO::ImageInput::open(ref_path);
  std::vector<uint8_t> ref(128 * 96 * 3);
  if (!in || !in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, ref.data())) return 0;
  double se = 0;
  int n = 0;
  *opaque = 0;
  for (int y = 2; y < 94; ++y) {
    for (int x = 2; x < 126; ++x) {
      const uint8_t* g = &got[4 * ((y + 12) * 160 + (x + 16))];
      *opaque += g[3] == 255;
      for (int c = 0; c < 3; ++c) {
        const double e = double(g[c]) - ref[3 * (y * 128 + x) + c];
        se += e * e;
        ++n;
      }
    }
  }
  *pixels = n / 3;
  return 10 * std::log10(255.0 * 255.0 / std::max(se / n, 1e-12));  // 120 dB: bit-exact
}

// A camera at the origin looking down -z, y up: f = 160 px at 160x120.
const char* kHeadOn =
    "camera = \"matrix\"\nwidth = 160\nheight = 120\n"
    "K = [160, 0, 79.5, 0, 160, 59.5, 0, 0, 1]\nworld_to_camera = [1, 0, 0, 0, 0, -1, 0, 0, 0, 0, "
    "-1, 0]\n"
    "exr = false\n";

class Composite : public ::testing::Test {
 protected:
  test::ScratchDir d_{"composite"};
  SynthOptions o_ = test::synth_options(2, 96, 72, 6);
  test::SynthStore base_{o_};
  std::string store_ = d_ / "s";
  void SetUp() override {
    std::filesystem::copy(base_.store, store_, std::filesystem::copy_options::recursive);
  }
  std::string job(const std::string& steps) {
    return "[job]\nstore = \"" + store_ + "\"\n\n" + steps;
  }
  // A job that plays `video` (its option lines) on a quad filling the head-on view and
  // renders it alone to out/f-FRAME.png.
  std::string tv_job(const std::string& video) {
    std::filesystem::create_directories(d_ / "out");
    return job("[[step]]\nop = \"composite.video\"\n" + video +
               "centre = [0, 0, -2]\nnormal = [0, 0, 1]\nsize = [1.6, 1.2]\nspacing = 0.05\n"
               "select_as = \"tv\"\n\n[[step]]\nop = \"ops.slice\"\n\n"
               "[[step]]\nop = \"render.splat\"\nselection = \"tv\"\n" +
               std::string(kHeadOn) + "output = \"" + d_ / "out" + "/f-{frame}\"\n");
  }
  // Runs `step` (an inserting step's TOML, selecting `selection`), then renders that
  // selection alone from the head-on camera to out/f-FRAME.png; returns frame 2's RGBA
  // (160x120; empty if the run failed, with a test failure).
  std::vector<uint8_t> render_head_on(const std::string& step, const std::string& selection) {
    std::filesystem::create_directories(d_ / "out");
    test::write_text(d_ / "j.toml",
                     job(step +
                         "\n[[step]]\nop = \"ops.slice\"\n\n[[step]]\nop = \"render.splat\"\n"
                         "selection = \"" +
                         selection + "\"\n" + std::string(kHeadOn) + "output = \"" + d_ / "out" +
                         "/f-{frame}\"\n"));
    const test::RunResult r = test::run_hv("run -q " + d_ / "j.toml");
    EXPECT_EQ(r.exit_code, 0) << r.output;
    int w = 0, h = 0;
    auto px = read_rgba8(d_ / "out/f-2.png", &w, &h);
    EXPECT_EQ(w, 160);
    EXPECT_EQ(h, 120);
    if (w != 160 || h != 120) px.clear();
    return px;
  }
  // The RGBA of the view's centre in out/f-FRAME.png (empty if unreadable).
  std::vector<uint8_t> centre_pixel(int frame) {
    int w = 0, h = 0;
    const auto px = read_rgba8(d_ / ("out/f-" + std::to_string(frame) + ".png"), &w, &h);
    if (px.empty()) return {};
    const size_t i = 4 * (static_cast<size_t>(h / 2) * w + w / 2);
    return std::vector<uint8_t>(px.begin() + i, px.begin() + i + 4);
  }
  // A horizontal 0.4 m white square 0.6 m above the floor (x 0.1 to 0.5, z -0.2 to 0.2),
  // seen from 3 m straight above at 320x240, rendered with `light` and without. Returns
  // the IoU of the darkened pixels with the floor rectangle [x0, x1] x [z0, z1] (the
  // analytic shadow), and counts the pixels that changed farther than 3 px from it.
  double shadow_iou(const std::string& light, double x0, double x1, double z0, double z1,
                    int* changed_outside);
};

double Composite::shadow_iou(const std::string& light, double x0, double x1, double z0, double z1,
                             int* changed_outside) {
  const std::string img = d_ / "white.png";
  write_png(img, 8, 8, [](int, int, uint8_t* c) { c[0] = c[1] = c[2] = 240; });
  const std::string view =
      "camera = \"matrix\"\nwidth = 320\nheight = 240\nK = [400, 0, 159.5, 0, 400, 119.5, 0, 0, "
      "1]\n"
      "world_to_camera = [1, 0, 0, -0.6, 0, 0, 1, 0, 0, -1, 0, 3]\n";
  std::filesystem::create_directories(d_ / "out");
  test::write_text(
      d_ / "j.toml",
      job("[[step]]\nop = \"composite.image\"\nimage = \"" + img +
          "\"\n"
          "centre = [0.3, 0.6, 0.0]\nnormal = [0, 1, 0]\nup = [0, 0, -1]\nsize = [0.4, 0.4]\n"
          "spacing = 0.01\n\n[[step]]\nop = \"ops.slice\"\n\n"
          "[[step]]\nop = \"render.splat\"\n" +
          view + "output = \"" + d_ / "out" + "/lit-{frame}\"\n" + light +
          (light.find("shadow_map_size") == std::string::npos ? "shadow_map_size = 4096\n" : "") +
          "shadow_strength = 0.6\n\n"
          "[[step]]\nop = \"render.splat\"\n" +
          view + "exr = false\noutput = \"" + d_ / "out" + "/unlit-{frame}\"\n"));
  test::RunResult r = test::run_hv("run -q " + d_ / "j.toml");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  int w = 0, h = 0;
  const auto lit = read_rgba8(d_ / "out/lit-2.png", &w, &h);
  const auto unlit = read_rgba8(d_ / "out/unlit-2.png", &w, &h);
  if (lit.empty() || lit.size() != unlit.size()) {
    ADD_FAILURE() << "no renders";
    return 0;
  }
  auto u_of = [](double x) { return 159.5 + 400 * (x - 0.6) / 3; };  // on the floor, 3 m below
  auto v_of = [](double z) { return 119.5 + 400 * z / 3; };
  int inter = 0, uni = 0, considered = 0;
  *changed_outside = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const size_t i = 4 * (static_cast<size_t>(y) * w + x);
      const bool analytic = x >= u_of(x0) && x <= u_of(x1) && y >= v_of(z0) && y <= v_of(z1);
      const bool near_edge =
          x >= u_of(x0) - 3 && x <= u_of(x1) + 3 && y >= v_of(z0) - 3 && y <= v_of(z1) + 3;
      const double drop =
          (unlit[i] + unlit[i + 1] + unlit[i + 2] - lit[i] - lit[i + 1] - lit[i + 2]) / 3.0;
      const bool dark = drop > 15;
      if (unlit[i + 3] == 255) {
        ++considered;
        inter += analytic && dark;
        uni += analytic || dark;
      }
      if (!near_edge) *changed_outside += std::memcmp(&lit[i], &unlit[i], 4) != 0;
    }
  }
  EXPECT_GT(considered, w * h / 2) << "the floor must fill most of the view";
  return uni ? static_cast<double>(inter) / uni : 0;
}

TEST_F(Composite, AnImageQuadSeenHeadOnRendersAsTheImage) {
  // A smooth 128x96 image on a 1.6 x 1.2 m quad 2 m away fills 128x96 pixels of the view:
  // one sample per output pixel, so the view is the image itself, offset by (16, 12).
  const std::string img = d_ / "poster.png";
  write_gradient_png(img);
  const auto got = render_head_on(
      "[[step]]\nop = \"composite.image\"\nimage = \"" + img +
          "\"\n"
          "centre = [0, 0, -2]\nnormal = [0, 0, 1]\nup = [0, 1, 0]\nsize = [1.6, 0]\n"
          "spacing = 0.0125\nframes = [2, 3]\nselect_as = \"poster\"\n",
      "poster");
  ASSERT_FALSE(got.empty());
  int w = 0, h = 0;
  // The image resampled to the view, over the quad's interior.
  int opaque = 0, pixels = 0;
  const double psnr = head_on_psnr(got, img, &opaque, &pixels);
  std::printf("image quad head-on: PSNR %.1f dB over %d pixels\n", psnr, pixels);
  // The issue asks for 40 dB; on these gradients (R and G rise 1.6 and 2 levels a pixel)
  // a quad misplaced by one pixel would still score about 40 dB (estimated, not run), so
  // the bar is higher (the render measures bit-exact).
  EXPECT_GE(psnr, 48.0) << "PSNR " << psnr << " dB";
  EXPECT_EQ(opaque, 92 * 124) << "the quad's interior is covered without holes";
  // Outside the quad nothing was drawn; frames outside frames = [2, 3] show no quad.
  EXPECT_EQ(got[4 * (5 * 160 + 5) + 3], 0);
  const auto none = read_rgba8(d_ / "out/f-0.png", &w, &h);
  ASSERT_FALSE(none.empty());
  EXPECT_EQ(none[4 * (60 * 160 + 80) + 3], 0) << "frame 0 is outside the quad's frames";
  // hv log names the step; the quad is an object of its own.
  test::RunResult r = test::run_hv("log --json " + store_);
  const auto log = nlohmann::json::parse(r.output);
  EXPECT_EQ(log.back().at("note").at("op"), "composite.image");
  std::unique_ptr<Store> s;
  ASSERT_TRUE(Store::open(Env::posix(), store_, OpenMode::kReadOnly, 1 << 20, &s).is_ok());
  EXPECT_EQ(s->objects().size(), 2u) << "the captured scene and the poster";
  EXPECT_EQ(s->selections().at("poster").count, 2u * 128 * 96) << "one sample per cell, two frames";
}

TEST_F(Composite, ATexturedMeshSeenHeadOnRendersAsItsTexture) {
  // The quad of the test above as an OBJ of two triangles with texture coordinates, its
  // texture named by its material (map_Kd): sampled on sub-triangles rather than a pixel
  // grid, so not bit-exact, but it must show the image where it is.
  const std::string img = d_ / "tex.png";
  write_gradient_png(img);
  test::write_text(d_ / "quad.mtl", "newmtl m\nKd 1 1 1\nmap_Kd tex.png\n");
  test::write_text(
      d_ / "quad.obj",
      "mtllib quad.mtl\nusemtl m\nv -0.8 -0.6 -2\nv 0.8 -0.6 -2\nv 0.8 0.6 -2\nv -0.8 0.6 -2\n"
      "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3\nf 1/1 3/3 4/4\n");
  const auto got = render_head_on("[[step]]\nop = \"composite.mesh\"\nmesh = \"" + d_ / "quad.obj" +
                                      "\"\n"
                                      "spacing = 0.005\nframes = [2, 2]\nselect_as = \"m\"\n",
                                  "m");
  ASSERT_FALSE(got.empty());
  int opaque = 0, pixels = 0;
  const double psnr = head_on_psnr(got, img, &opaque, &pixels);
  std::printf("textured mesh head-on: PSNR %.1f dB over %d pixels, %d opaque\n", psnr, pixels,
              opaque);
  // The issue asks for 40 dB for image quads; a texture off by one pixel would still score
  // about 44 dB on these gradients (estimated, not run), so the bar is higher (the render
  // measures 88.7 dB).
  EXPECT_GE(psnr, 60.0) << "PSNR " << psnr << " dB";
  EXPECT_EQ(opaque, 92 * 124) << "covered without holes";
}

TEST_F(Composite, AVideoQuadAtStoreFrameFShowsVideoFrameFMinusStartAtItsOwnRate) {
  // Four solid frames; played at half the store's rate from store frame 1, store frame f
  // shows video frame floor((f - 1) / 2).
  const uint8_t colours[4][3] = {{200, 30, 30}, {30, 200, 30}, {30, 30, 200}, {220, 220, 40}};
  std::filesystem::create_directories(d_ / "video");
  for (int k = 0; k < 4; ++k) {
    write_png(d_ / ("video/v-" + std::to_string(100 + k) + ".png"), 32, 24,
              [&](int, int, uint8_t* c) {
                for (int i = 0; i < 3; ++i) c[i] = colours[k][i];
              });
  }
  test::write_text(d_ / "j.toml", tv_job("video = \"" + d_ / "video/v-{frame}.png" +
                                         "\"\nvideo_first = 100\n"
                                         "video_fps = " +
                                         std::to_string(o_.fps / 2) + "\nstart = 1\n"));
  test::RunResult r = test::run_hv("run -q " + d_ / "j.toml");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (int f = 0; f < 6; ++f) {
    const auto c = centre_pixel(f);
    ASSERT_EQ(c.size(), 4u) << f;
    if (f == 0) {
      EXPECT_EQ(c[3], 0) << "before start the quad is not there";
      continue;
    }
    const int k = (f - 1) / 2;
    EXPECT_EQ(c[3], 255) << f;
    for (int i = 0; i < 3; ++i)
      EXPECT_NEAR(c[i], colours[k][i], 1) << "store frame " << f << " channel " << i;
  }
}

TEST_F(Composite, AVideoFileIsDecodedAtTheStoresRate) {
  if (std::system("ffmpeg -version > /dev/null 2>&1") != 0)
    GTEST_SKIP() << "ffmpeg is not installed";
  // Three solid frames at 12.5 fps in an MP4: at the store's 25 fps each shows for two
  // store frames from `start` = 0 (H.264's 4:2:0 chroma moves solid colours a little).
  const uint8_t colours[3][3] = {{200, 40, 40}, {40, 200, 40}, {40, 40, 200}};
  std::filesystem::create_directories(d_ / "src");
  for (int k = 0; k < 3; ++k) {
    write_png(d_ / ("src/s-" + std::to_string(k) + ".png"), 64, 48, [&](int, int, uint8_t* c) {
      for (int i = 0; i < 3; ++i) c[i] = colours[k][i];
    });
  }
  const std::string mp4 = d_ / "clip.mp4";
  ASSERT_EQ(std::system(("ffmpeg -v error -y -framerate 12.5 -i " + d_ / "src/s-%d.png" +
                         " -c:v libx264 -pix_fmt yuv420p -crf 1 " + mp4)
                            .c_str()),
            0);
  test::write_text(d_ / "j.toml", tv_job("video = \"" + mp4 + "\"\nstart = 0\n"));
  auto scratch_folders = [] {
    int n = 0;
    for (const auto& e :
         std::filesystem::directory_iterator(std::filesystem::temp_directory_path())) {
      n += e.path().filename().string().rfind("hv-video-", 0) == 0;
    }
    return n;
  };
  const int before = scratch_folders();
  test::RunResult r = test::run_hv("run -q " + d_ / "j.toml");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (int f = 0; f < 6; ++f) {
    const auto c = centre_pixel(f);
    ASSERT_EQ(c.size(), 4u) << f;
    for (int i = 0; i < 3; ++i)
      EXPECT_NEAR(c[i], colours[f / 2][i], 8) << "store frame " << f << " channel " << i;
  }
  EXPECT_LE(scratch_folders(), before) << "the decoded frames are temporary";
}

TEST_F(Composite, AnInsertedQuadCastsTheAnalyticShadowUnderADirectionalLightAndNothingElseChanges) {
  // Lit along (1, -1, 0): the shadow is the square moved 0.6 m along x on the floor.
  int changed = -1;
  const double iou = shadow_iou("light = \"directional\"\nlight_direction = [1, -1, 0]\n", 0.7, 1.1,
                                -0.2, 0.2, &changed);
  std::printf("directional shadow: IoU %.4f against the analytic square\n", iou);
  EXPECT_GE(iou, 0.95);
  EXPECT_EQ(changed, 0) << "only the shadow may change";
  // The EXR carries the shadow for grading.
  auto exr = OIIO::ImageInput::open(d_ / "out/lit-2.exr");
  ASSERT_TRUE(exr);
  const auto& names = exr->spec().channelnames;
  EXPECT_NE(std::find(names.begin(), names.end(), "shadow"), names.end());
}

TEST_F(Composite, AColouredLightsShadowTakesItsColour) {
  // An orange light (linear 1, 0.5, 0): its shadow takes 0.6 of red, 0.3 of green and no
  // blue, in linear light, where the shadow is full (the analytic one, 4 px in).
  int outside = 0;
  const double iou = shadow_iou(
      "light = \"directional\"\nlight_direction = [1, -1, 0]\nlight_colour = [1, 0.5, 0]\n", 0.7,
      1.1, -0.2, 0.2, &outside);
  EXPECT_GE(iou, 0.95);
  int w = 0, h = 0;
  const auto lit = read_rgba8(d_ / "out/lit-2.png", &w, &h);
  const auto unlit = read_rgba8(d_ / "out/unlit-2.png", &w, &h);
  ASSERT_EQ(lit.size(), unlit.size());
  auto lin = [](uint8_t v) {
    const double c = v / 255.0;
    return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
  };
  double keep[3] = {0, 0, 0};
  int n = 0, blue_changed = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const size_t i = 4 * (static_cast<size_t>(y) * w + x);
      blue_changed += lit[i + 2] != unlit[i + 2];
      // Full shadow: the floor 0.7-1.1 x 0.2-0.2 m seen from 3 m above, 4 px in.
      const double u0 = 159.5 + 400 * (0.7 - 0.6) / 3 + 4, u1 = 159.5 + 400 * (1.1 - 0.6) / 3 - 4;
      const double v0 = 119.5 + 400 * -0.2 / 3 + 4, v1 = 119.5 + 400 * 0.2 / 3 - 4;
      if (x < u0 || x > u1 || y < v0 || y > v1 || unlit[i + 3] != 255) continue;
      for (int c = 0; c < 3; ++c) keep[c] += lin(lit[i + c]) / std::max(lin(unlit[i + c]), 1e-6);
      ++n;
    }
  }
  ASSERT_GT(n, 100);
  for (double& k : keep) k /= n;
  std::printf("orange light's shadow: IoU %.3f; keeps R %.3f G %.3f B %.3f of the light (%d px)\n",
              iou, keep[0], keep[1], keep[2], n);
  EXPECT_NEAR(keep[0], 0.4, 0.03);
  EXPECT_NEAR(keep[1], 0.7, 0.03);
  EXPECT_EQ(blue_changed, 0) << "no blue in the light: no blue taken anywhere";
}

TEST_F(Composite, APointLightCastsTheCentralProjectionAcrossItsCubeMapFaces) {
  // From (-0.9, 1.8, 0), 1.2 m above the square: its shadow is the square scaled by 1.5
  // about the light, x 0.6 to 1.2 and z -0.3 to 0.3, and it crosses the seam between
  // the cube map's +x and -y faces (where |dx| = 1.8).
  int changed = -1;
  const double iou =
      shadow_iou("light = \"point\"\nlight_position = [-0.9, 1.8, 0]\nshadow_map_size = 2048\n",
                 0.6, 1.2, -0.3, 0.3, &changed);
  std::printf("point-light shadow: IoU %.4f against the central projection\n", iou);
  EXPECT_GE(iou, 0.95);
  EXPECT_EQ(changed, 0) << "only the shadow may change";
}

// A mesh sampled and splatted against the same mesh ray-cast: a cube of side 0.6 m turned
// to show three faces, 2 m in front of a 320x240 camera with f = 320 px.
TEST_F(Composite, AMeshSampledAndSplattedMatchesTheMeshRasterised) {
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  const Eigen::Vector3d centre(0.1, 0.05, -2.0);
  std::vector<Eigen::Vector3d> v;
  for (int i = 0; i < 8; ++i) {
    v.push_back(centre +
                R * (0.3 * Eigen::Vector3d(i & 1 ? 1 : -1, i & 2 ? 1 : -1, i & 4 ? 1 : -1)));
  }
  // Faces counter-clockwise seen from outside.
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  std::string off = "OFF\n8 6 0\n";
  for (const auto& p : v)
    off += std::to_string(p.x()) + " " + std::to_string(p.y()) + " " + std::to_string(p.z()) + "\n";
  for (const auto& q : quads) {
    off += "4 " + std::to_string(q[0]) + " " + std::to_string(q[1]) + " " + std::to_string(q[2]) +
           " " + std::to_string(q[3]) + "\n";
  }
  test::write_text(d_ / "cube.off", off);
  std::filesystem::create_directories(d_ / "out");
  test::write_text(
      d_ / "j.toml",
      job("[[step]]\nop = \"composite.mesh\"\nmesh = \"" + d_ / "cube.off" +
          "\"\n"
          "colour = [180, 120, 60]\nspacing = 0.004\nframes = [1, 1]\nselect_as = \"cube\"\n\n"
          "[[step]]\nop = \"ops.slice\"\n\n[[step]]\nop = \"render.splat\"\nselection = \"cube\"\n"
          "camera = \"matrix\"\nwidth = 320\nheight = 240\nK = [320, 0, 159.5, 0, 320, 119.5, 0, "
          "0, 1]\n"
          "world_to_camera = [1, 0, 0, 0, 0, -1, 0, 0, 0, 0, -1, 0]\npng = false\ndepth_tolerance "
          "= 0.005\n"
          "output = \"" +
          d_ / "out" + "/m-{frame}\"\n"));
  test::RunResult r = test::run_hv("run -q " + d_ / "j.toml");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  auto in = OIIO::ImageInput::open(d_ / "out/m-1.exr");
  ASSERT_TRUE(in);
  const auto& names = in->spec().channelnames;
  const int ca = static_cast<int>(std::find(names.begin(), names.end(), "A") - names.begin());
  const int cz = static_cast<int>(std::find(names.begin(), names.end(), "Z") - names.begin());
  std::vector<float> alpha(320 * 240), z(320 * 240);
  ASSERT_TRUE(in->read_image(0, 0, ca, ca + 1, OIIO::TypeDesc::FLOAT, alpha.data()));
  ASSERT_TRUE(in->read_image(0, 0, cz, cz + 1, OIIO::TypeDesc::FLOAT, z.data()));
  // The reference: each pixel's ray against the 12 triangles (Moller-Trumbore).
  int both = 0, either = 0, close = 0;
  double worst = 0;
  for (int y = 0; y < 240; ++y) {
    for (int x = 0; x < 320; ++x) {
      const Eigen::Vector3d d =
          Eigen::Vector3d((x - 159.5) / 320, -(y - 119.5) / 320, -1);  // camera z = -world z
      double best = 1e30;
      for (const auto& q : quads) {
        for (int k = 0; k < 2; ++k) {
          const Eigen::Vector3d a = v[q[0]], b = v[q[1 + k]], c = v[q[2 + k]];
          const Eigen::Vector3d e1 = b - a, e2 = c - a, p = d.cross(e2);
          const double det = e1.dot(p);
          if (std::abs(det) < 1e-12) continue;
          const Eigen::Vector3d s0 = -a;
          const double u = s0.dot(p) / det;
          const Eigen::Vector3d qv = s0.cross(e1);
          const double w = d.dot(qv) / det, t = e2.dot(qv) / det;
          if (u >= 0 && w >= 0 && u + w <= 1 && t > 0) best = std::min(best, t);
        }
      }
      const bool ref = best<1e29, got = alpha[y * 320 + x]> 0.5f;
      both += ref && got;
      either += ref || got;
      if (ref && got) {
        const double e =
            std::abs(z[y * 320 + x] - best) / best;  // t is the camera depth: d has z = -1
        worst = std::max(worst, e);
        close += e < 0.01;
      }
    }
  }
  const double iou = static_cast<double>(both) / either;
  std::printf(
      "mesh splatted vs rasterised: silhouette IoU %.4f over %d px; depth within 1 %% on %.4f, "
      "worst %.4f\n",
      iou, either, static_cast<double>(close) / both, worst);
  EXPECT_GE(iou, 0.97);
  EXPECT_GE(static_cast<double>(close) / both, 0.99);
}

TEST_F(Composite, BadMediaIsOneClearErrorAndTheStoreIsUnchanged) {
  const std::string before = test::store_digest(store_);
  const std::string img = d_ / "p.png";
  write_png(img, 8, 8, [](int, int, uint8_t* c) { c[0] = c[1] = c[2] = 100; });
  test::write_text(d_ / "broken.png", "not a png at all");
  struct Case {
    std::string step, expect;
  } cases[] = {
      {"image = \"" + d_ / "missing.png" + "\"\ncentre = [0, 0, -2]\n",
       "missing.png: no such image file"},
      {"image = \"" + d_ / "broken.png" + "\"\ncentre = [0, 0, -2]\n",
       "broken.png: cannot read the image"},
      {"image = \"" + img + "\"\ncorners = [0, 0, 0, 1, 0, 0, 2, 0, 0, 3, 0, 0]\n",
       "not a parallelogram with area"},
      {"image = \"" + img + "\"\ncentre = [0, 0, -2]\nnormal = [0, 1, 0]\nup = [0, 2, 0]\n",
       "not parallel"},
      {"image = \"" + img + "\"\n", "place the quad by corners or by centre"},
  };
  test::write_text(d_ / "broken.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n");
  test::write_text(d_ / "tri.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  test::write_text(d_ / "tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1\nf 1 2 3\n");
  test::write_text(d_ / "mat.mtl", "newmtl m\nmap_Kd gone.png\n");
  test::write_text(d_ / "mat.obj",
                   "mtllib mat.mtl\nusemtl m\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1\n");
  const Case meshes[] = {
      {"mesh = \"" + d_ / "missing.obj" + "\"\n", "missing.obj: no such mesh file"},
      {"mesh = \"" + d_ / "broken.off" + "\"\n", "broken.off: cannot read the mesh"},
      {"mesh = \"" + d_ / "tri.off" + "\"\ntexture = \"" + img + "\"\n",
       "it has no texture coordinates"},
      {"mesh = \"" + d_ / "tri.obj" + "\"\ntexture = \"" + img + "\"\n",
       "1 of its 2 faces have no texture coordinates"},
      {"mesh = \"" + d_ / "mat.obj" + "\"\ntexture = \"" + d_ / "nope.png" + "\"\n",
       "nope.png: no such image file"},
      {"mesh = \"" + d_ / "mat.obj" + "\"\n", "gone.png: no such image file"},
  };
  for (const Case& c : meshes) {
    test::write_text(d_ / "bad.toml", job("[[step]]\nop = \"composite.mesh\"\n" + c.step));
    const test::RunResult r = test::run_hv("run -q " + d_ / "bad.toml");
    EXPECT_EQ(r.exit_code, 1) << c.step << r.output;
    EXPECT_NE(r.output.find("bad.toml:"), std::string::npos) << "names the job file: " << r.output;
    EXPECT_NE(r.output.find(c.expect), std::string::npos) << r.output;
  }
  for (const Case& c : cases) {
    test::write_text(d_ / "bad.toml", job("[[step]]\nop = \"composite.image\"\n" + c.step));
    const test::RunResult r = test::run_hv("run -q " + d_ / "bad.toml");
    EXPECT_EQ(r.exit_code, 1) << c.step << r.output;
    EXPECT_NE(r.output.find("bad.toml:"), std::string::npos) << "names the job file: " << r.output;
    EXPECT_NE(r.output.find(c.expect), std::string::npos) << r.output;
  }
  test::write_text(d_ / "bad.toml",
                   job("[[step]]\nop = \"composite.video\"\nvideo = \"" + d_ / "v.png" +
                       "\"\n"
                       "centre = [0, 0, -2]\n"));
  const test::RunResult r = test::run_hv("run -q " + d_ / "bad.toml");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("has no {frame} field"), std::string::npos) << r.output;
  EXPECT_EQ(test::store_digest(store_), before);
}

}  // namespace
}  // namespace hv
