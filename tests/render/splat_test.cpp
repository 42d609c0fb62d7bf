// EWA splatting quality with real numbers: re-rendering an input camera (synthetic), a
// held-back real camera (MSR Breakdancers) against a nearest-point forward warp, and
// thread-count independence.
#include "render/render.h"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <cmath>

#include "ops/ops.h"
#include "tests/support/synth_store.h"

namespace hv {
namespace {

namespace OIIO = OIIO_NAMESPACE;

// PSNR of 8-bit sRGB over pixels where mask is set.
double psnr(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b, const std::vector<uint8_t>& mask) {
  double se = 0;
  size_t n = 0;
  for (size_t i = 0; i < mask.size(); ++i) {
    if (!mask[i]) continue;
    for (int c = 0; c < 3; ++c) {
      const double d = double(a[3 * i + c]) - b[3 * i + c];
      se += d * d;
    }
    n += 3;
  }
  return n ? 10 * std::log10(255.0 * 255.0 / (se / n)) : 0;
}

std::vector<uint8_t> to_rgb8(const Image& img) {
  std::vector<uint8_t> out(3 * static_cast<size_t>(img.width) * img.height);
  for (size_t i = 0; i < out.size() / 3; ++i) {
    for (int c = 0; c < 3; ++c) out[3 * i + c] = img.srgb8(i, c);
  }
  return out;
}

TEST(Splat, ReRenderingAnInputCameraReachesThirtyFiveDecibels) {
  SynthOptions o = test::small_synth(2);
  o.cameras = 4;
  o.width = 320;
  o.height = 240;
  test::SynthStore synth(o);
  std::unique_ptr<Store> store;
  ASSERT_TRUE(Store::open(Env::posix(), synth.store, OpenMode::kReadOnly, 256 << 20, &store).is_ok());
  std::vector<SliceSample> samples;
  ASSERT_TRUE(read_slice(*store, Hyperslice::time_range(1, 1, o.fps), 0, &samples, nullptr).is_ok());
  for (int cam : {0, 2}) {
    Image img;
    SplatStats st;
    SplatOptions so;  // defaults, plus view-dependent texturing from the capture cameras
    for (const CaptureCamera& cc : synth.capture.cameras) so.camera_centres.push_back(cc.camera.centre());
    splat_render(samples, synth.capture.cameras[cam].camera, so, &img, &st);
    FrameImages in;
    ASSERT_TRUE(load_camera_frame(synth.capture, cam, 1, &in).is_ok());
    std::vector<uint8_t> mask(in.depth.size());
    size_t covered = 0;
    for (size_t i = 0; i < mask.size(); ++i) {
      mask[i] = in.depth[i] > 0;
      covered += img.rgba[4 * i + 3] > 0.5f && mask[i];
    }
    const double db = psnr(to_rgb8(img), in.rgb, mask);
    std::printf("[ figures  ] synthetic cam%d re-rendered from all 4 cameras: PSNR %.2f dB over %zu valid pixels "
                "(%.1f%% covered)\n", cam, db, static_cast<size_t>(std::count(mask.begin(), mask.end(), 1)),
                100.0 * covered / std::count(mask.begin(), mask.end(), 1));
    EXPECT_GE(db, 35.0);
    EXPECT_GT(double(covered) / std::count(mask.begin(), mask.end(), 1), 0.99) << "hole-free";
  }
}

// Nearest-point forward warp: each sample to its nearest pixel, nearest depth wins.
std::vector<uint8_t> forward_warp(const std::vector<SliceSample>& s, const Camera& cam, std::vector<uint8_t>* hit) {
  std::vector<uint8_t> rgb(3 * static_cast<size_t>(cam.width) * cam.height, 0);
  std::vector<float> z(static_cast<size_t>(cam.width) * cam.height, INFINITY);
  hit->assign(z.size(), 0);
  for (const SliceSample& p : s) {
    double u, v, d;
    if (!cam.project(Eigen::Vector3d(p.position[0], p.position[1], p.position[2]), &u, &v, &d)) continue;
    const long col = std::lround(u), row = std::lround(cam.row_of_v(v));
    if (col < 0 || col >= cam.width || row < 0 || row >= cam.height) continue;
    const size_t i = static_cast<size_t>(row) * cam.width + col;
    if (d < z[i]) {
      z[i] = static_cast<float>(d);
      (*hit)[i] = 1;
      for (int c = 0; c < 3; ++c) rgb[3 * i + c] = p.colour[c];
    }
  }
  return rgb;
}

// The MSR Breakdancers sample (shared/data): its capture, and frame 0 of cam0 as slice
// samples (back-projected, Eq. 1-2).
void msr_cam0_frame0(Capture* cap, FrameImages* im0, std::vector<SliceSample>* samples) {
  MsrImportOptions mo;
  mo.calib_path = test::shared_data() + "/msr_breakdancers_2cam/calibParams-breakdancers-cam0-cam1.txt";
  ASSERT_TRUE(import_msr(mo, cap).is_ok());
  ASSERT_TRUE(load_camera_frame(*cap, 0, 0, im0).is_ok());
  std::vector<Hypersurfel> surfels;
  BackprojectStats bs;
  backproject_view(cap->cameras[0].camera, 0, *im0, true, 0.0f, BackprojectOptions{}, &surfels, &bs);
  const Hyperslice slice = Hyperslice::time_range(0, 0, cap->fps);
  samples->resize(surfels.size());
  for (size_t i = 0; i < surfels.size(); ++i) slice.project(surfels[i], 1.0 / cap->fps, &(*samples)[i]);
}

TEST(Splat, HeldBackRealCameraBeatsANearestPointForwardWarp) {
  Capture cap;
  FrameImages im0, im1;
  std::vector<SliceSample> samples;
  ASSERT_NO_FATAL_FAILURE(msr_cam0_frame0(&cap, &im0, &samples));
  ASSERT_TRUE(load_camera_frame(cap, 1, 0, &im1).is_ok());
  const Camera& cam1 = cap.cameras[1].camera;
  std::vector<uint8_t> seen;
  const std::vector<uint8_t> warp = forward_warp(samples, cam1, &seen);
  Image img;
  SplatStats st;
  splat_render(samples, cam1, SplatOptions{}, &img, &st);
  // Compare over the pixels cam0 sees: covered by the splats (alpha > 0.5) and in the
  // warp's footprint after closing its one-pixel cracks.
  std::vector<uint8_t> mask(seen.size(), 0);
  size_t cracks = 0;
  for (int r = 1; r + 1 < cam1.height; ++r) {
    for (int c = 1; c + 1 < cam1.width; ++c) {
      const size_t i = static_cast<size_t>(r) * cam1.width + c;
      int around = 0;
      for (int dr = -1; dr <= 1; ++dr)
        for (int dc = -1; dc <= 1; ++dc) around += seen[i + dr * cam1.width + dc];
      mask[i] = around >= 5 && img.rgba[4 * i + 3] > 0.5f;
      cracks += mask[i] && !seen[i];
    }
  }
  const double splat_db = psnr(to_rgb8(img), im1.rgb, mask);
  const double warp_db = psnr(warp, im1.rgb, mask);
  std::printf("[ figures  ] MSR cam1 from cam0: EWA splatting %.2f dB, nearest-point forward warp %.2f dB "
              "(%zu pixels, %zu of them cracks in the warp)\n",
              splat_db, warp_db, static_cast<size_t>(std::count(mask.begin(), mask.end(), 1)), cracks);
  EXPECT_GT(splat_db, warp_db);
}

// The PNG's partial-alpha pixels (boundary matting) carry the colour the EXR does:
// straight alpha, un-premultiplied in linear light, then encoded. MSR cam0 re-rendered
// from its own samples and written as PNG is read back as stored and compared with its
// input image per alpha band (issue 11 measured +150 levels below alpha 0.25 on real
// footage: OIIO divided the already-straight colour by alpha a second time).
TEST(Splat, PngPartialAlphaPixelsKeepTheInputsBrightness) {
  Capture cap;
  FrameImages im0;
  std::vector<SliceSample> samples;
  ASSERT_NO_FATAL_FAILURE(msr_cam0_frame0(&cap, &im0, &samples));
  const Camera& cam0 = cap.cameras[0].camera;
  Image img;
  SplatStats st;
  splat_render(samples, cam0, SplatOptions{}, &img, &st);
  test::ScratchDir d("png-matting");
  ASSERT_TRUE(write_png(img, d / "cam0.png").is_ok());
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);  // as stored: OIIO would premultiply on read
  auto in = OIIO::ImageInput::open(d / "cam0.png", &config);
  ASSERT_TRUE(in);
  std::vector<uint8_t> got(4 * static_cast<size_t>(cam0.width) * cam0.height);
  ASSERT_TRUE(in->read_image(0, 0, 0, 4, OIIO::TypeDesc::UINT8, got.data()));
  // Bands of alpha: (0, 0.25), [0.25, 0.5), [0.5, 0.75), [0.75, 1), and 1.
  double err[5] = {0, 0, 0, 0, 0};
  int n[5] = {0, 0, 0, 0, 0};
  for (size_t i = 0; i < static_cast<size_t>(cam0.width) * cam0.height; ++i) {
    const int a = got[4 * i + 3];
    if (a == 0) continue;
    const int band = a == 255 ? 4 : std::min(3, a * 4 / 255);
    double e = 0;
    for (int c = 0; c < 3; ++c) e += (double(got[4 * i + c]) - im0.rgb[3 * i + c]) / 3;
    err[band] += e;
    ++n[band];
  }
  for (int b = 0; b < 5; ++b) err[b] = n[b] ? err[b] / n[b] : 0;
  std::printf("[ figures  ] MSR cam0 from its own samples, PNG: mean brightness error by alpha band (levels): "
              "<0.25 %+.1f (%d px), <0.5 %+.1f (%d), <0.75 %+.1f (%d), <1 %+.1f (%d), 1 %+.1f (%d)\n",
              err[0], n[0], err[1], n[1], err[2], n[2], err[3], n[3], err[4], n[4]);
  ASSERT_GT(n[4], cam0.width * cam0.height / 2);
  for (int b = 0; b < 4; ++b) {
    ASSERT_GT(n[b], 100) << "band " << b << ": too few pixels to measure";
    EXPECT_LT(std::abs(err[b] - err[4]), 2.0) << "band " << b;  // the target
  }
}

TEST(Splat, OneAndManyThreadsRenderBitIdenticalFrames) {
  test::SynthStore synth(test::small_synth(1));
  std::unique_ptr<Store> store;
  ASSERT_TRUE(Store::open(Env::posix(), synth.store, OpenMode::kReadOnly, 64 << 20, &store).is_ok());
  std::vector<SliceSample> samples;
  ASSERT_TRUE(read_slice(*store, Hyperslice::time_range(0, 0, 25), 0, &samples, nullptr).is_ok());
  SplatOptions one, many;
  one.threads = 1;
  many.threads = 2;
  many.tile_px = 16;  // another tiling too
  Image a, b;
  splat_render(samples, synth.capture.cameras[1].camera, one, &a, nullptr);
  splat_render(samples, synth.capture.cameras[1].camera, many, &b, nullptr);
  EXPECT_EQ(a.rgba, b.rgba);
  EXPECT_EQ(a.z, b.z);
  EXPECT_EQ(a.id, b.id);
}

TEST(Splat, MattingFadesSilhouettesOverTheBackground) {
  // Two parallel layers: a small square in front of a large one. The front square's
  // edge samples are boundary-flagged; with matting their pixels mix both colours.
  auto layer = [](float z, int half_steps, uint8_t grey, bool flag_edges, std::vector<SliceSample>* out) {
    const float step = 0.01f;
    for (int i = -half_steps; i <= half_steps; ++i) {
      for (int j = -half_steps; j <= half_steps; ++j) {
        SliceSample s{};
        s.position[0] = i * step;
        s.position[1] = j * step;
        s.position[2] = z;
        s.cov[0] = s.cov[3] = step * step;
        s.colour[0] = s.colour[1] = s.colour[2] = grey;
        const bool edge = std::abs(i) == half_steps || std::abs(j) == half_steps;
        s.flags = flag_edges && edge ? kFlagBoundary : 0;
        s.label = grey;
        out->push_back(s);
      }
    }
  };
  std::vector<SliceSample> s;
  layer(1.0f, 20, 250, true, &s);   // 0.4 m square at 1 m
  layer(2.0f, 100, 20, false, &s);  // 2 m square at 2 m
  Camera cam = pinhole(200, 200, 40, look_at(0, Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, -1, 0)));
  SplatOptions on, off;
  off.boundary_alpha = 1.0;
  Image a, b;
  splat_render(s, cam, on, &a, nullptr);
  splat_render(s, cam, off, &b, nullptr);
  double u, v, d;
  ASSERT_TRUE(cam.project(Eigen::Vector3d(0.2, 0.0, 1.0), &u, &v, &d));  // the front square's right edge
  const size_t edge = static_cast<size_t>(std::lround(v)) * 200 + std::lround(u);
  const size_t centre = 100 * 200 + 100;
  EXPECT_EQ(a.id[centre], 250u);
  EXPECT_NEAR(a.rgba[4 * centre + 3], 1.0f, 1e-3);
  const int grey_on = a.srgb8(edge, 0), grey_off = b.srgb8(edge, 0);
  std::printf("[ figures  ] silhouette pixel grey: %d with matting, %d without (front 250, back 20)\n", grey_on, grey_off);
  EXPECT_LT(grey_on, grey_off - 20) << "matting blends the edge with the background";
  EXPECT_GT(grey_on, 20 + 20);
  EXPECT_NEAR(a.rgba[4 * edge + 3], 1.0f, 1e-3) << "front over an opaque back stays opaque";
}

}  // namespace
}  // namespace hv
