// EWA splatting quality with real numbers: re-rendering an input camera (synthetic), a
// held-back real camera (MSR Breakdancers) against a nearest-point forward warp, and
// thread-count independence.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>

#include "ops/ops.h"
#include "render/camera_path.h"
#include "render/render.h"
#include "tests/support/synth_store.h"

namespace hv {
namespace {

namespace OIIO = OIIO_NAMESPACE;

double psnr(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b,
            const std::vector<uint8_t>& mask) {
  return psnr_rgb8(a, b, mask);
}
std::vector<uint8_t> to_rgb8(const Image& img) { return to_srgb8_rgb(img); }

// Frame `frame` of a 4-camera, 320x240 synthetic capture as slice samples.
struct FourCameras {
  std::unique_ptr<test::SynthStore> synth;
  SynthOptions options;
  std::vector<SliceSample> samples;
};
void four_cameras(int frames, int frame, FourCameras* out) {
  out->options = test::small_synth(frames);
  out->options.cameras = 4;
  out->options.width = 320;
  out->options.height = 240;
  out->synth = std::make_unique<test::SynthStore>(out->options);
  std::unique_ptr<Store> store;
  ASSERT_TRUE(
      Store::open(Env::posix(), out->synth->store, OpenMode::kReadOnly, 256 << 20, &store).is_ok());
  ASSERT_TRUE(read_slice(*store, Hyperslice::time_range(frame, frame, out->options.fps), 0,
                         &out->samples, nullptr)
                  .is_ok());
}

// The view halfway between capture cameras a and b (same intrinsics as a).
Camera halfway(const Camera& a, const Camera& b) {
  CameraPath path;
  path.intrinsics = a;
  for (const Camera* c : {&a, &b}) {
    CameraKey k;
    k.frame = c == &a ? 0 : 1;
    k.position = c->centre();
    k.orientation = Eigen::Quaterniond(Eigen::Matrix3d(c->R.transpose()));
    path.keys.push_back(k);
  }
  return path.at(0.5);
}

// An input camera re-rendered from all cameras keeps the quality of its own samples:
// the view weighting and the free-space rule (render/splat.h) let its own samples decide
// its view (issue 11: never more than 1 dB below; before them, 5 dB below). Its own
// samples re-render it at 42 dB or more (issue 11; 41.6 / 42.1 with colour blended with
// the footprint's weights, 44.2 / 44.7 with colour_power 1.25).
TEST(Splat, ReRenderingAnInputCameraFromAllCamerasKeepsItsOwnSamplesQuality) {
  FourCameras four;
  ASSERT_NO_FATAL_FAILURE(four_cameras(2, 1, &four));
  const test::SynthStore& synth = *four.synth;
  const std::vector<SliceSample>& samples = four.samples;
  for (int cam : {0, 2}) {
    SplatOptions so;  // defaults, plus view-dependent texturing from the capture cameras
    for (const CaptureCamera& cc : synth.capture.cameras)
      so.camera_centres.push_back(cc.camera.centre());
    std::vector<SliceSample> own;
    for (const SliceSample& s : samples) {
      if (s.camera == cam) own.push_back(s);
    }
    Image img, own_img;
    SplatStats st;
    splat_render(samples, synth.capture.cameras[cam].camera, so, &img, &st);
    splat_render(own, synth.capture.cameras[cam].camera, so, &own_img, &st);
    FrameImages in;
    ASSERT_TRUE(load_camera_frame(synth.capture, cam, 1, &in).is_ok());
    std::vector<uint8_t> mask(in.depth.size()), both(in.depth.size());
    size_t covered = 0;
    for (size_t i = 0; i < mask.size(); ++i) {
      mask[i] = in.depth[i] > 0;
      covered += img.rgba[4 * i + 3] > 0.5f && mask[i];
      both[i] = mask[i] && img.rgba[4 * i + 3] > 0.5f && own_img.rgba[4 * i + 3] > 0.5f;
    }
    const double db = psnr(to_rgb8(img), in.rgb, mask);
    const double all_db = psnr(to_rgb8(img), in.rgb, both),
                 own_db = psnr(to_rgb8(own_img), in.rgb, both);
    const size_t valid = static_cast<size_t>(std::count(mask.begin(), mask.end(), 1));
    std::printf(
        "[ figures  ] synthetic cam%d re-rendered from all 4 cameras: PSNR %.2f dB over %zu valid "
        "pixels "
        "(%.1f%% covered); over the %zu both cover, %.2f dB from all cameras, %.2f from its own "
        "samples\n",
        cam, db, valid, 100.0 * covered / valid,
        static_cast<size_t>(std::count(both.begin(), both.end(), 1)), all_db, own_db);
    EXPECT_GE(db, 41.0);
    EXPECT_GE(own_db, 42.0);
    EXPECT_GE(all_db, own_db - 1.0);
    EXPECT_GT(double(covered) / valid, 0.99) << "hole-free";
  }
}

// The lossy codec (docs/format/store.md, "Lossy codec") at under half the bytes renders
// the input cameras within 0.5 dB of the lossless store (issue 12), and a view between
// cameras as the lossless store does.
TEST(Splat, ALossyStoreRendersAsTheLosslessOneAtUnderHalfItsBytes) {
  SynthOptions o = test::small_synth(2);
  o.cameras = 4;
  o.width = 320;
  o.height = 240;
  const test::SynthStore lossless(o), lossy(o, 0.0, TileCodec::kZstdLossy);
  double bytes[2];
  std::vector<SliceSample> samples[2];
  for (int k = 0; k < 2; ++k) {
    std::unique_ptr<Store> store;
    ASSERT_TRUE(Store::open(Env::posix(), (k ? lossy : lossless).store, OpenMode::kReadOnly,
                            256 << 20, &store)
                    .is_ok());
    bytes[k] = store->summary().bytes_per_hypersurfel();
    ASSERT_TRUE(
        read_slice(*store, Hyperslice::time_range(1, 1, o.fps), 0, &samples[k], nullptr).is_ok());
  }
  ASSERT_EQ(samples[0].size(), samples[1].size());
  std::printf("[ figures  ] bytes a hypersurfel: %.2f lossless, %.2f lossy\n", bytes[0], bytes[1]);
  EXPECT_LT(bytes[1], 0.5 * bytes[0]);
  const test::SynthStore& synth = lossless;
  SplatOptions so;
  for (const CaptureCamera& cc : synth.capture.cameras)
    so.camera_centres.push_back(cc.camera.centre());
  for (int cam : {0, 2}) {
    FrameImages in;
    ASSERT_TRUE(load_camera_frame(synth.capture, cam, 1, &in).is_ok());
    std::vector<uint8_t> mask(in.depth.size());
    for (size_t i = 0; i < mask.size(); ++i) mask[i] = in.depth[i] > 0;
    double db[2];
    Image img[2];
    for (int k = 0; k < 2; ++k) {
      SplatStats st;
      splat_render(samples[k], synth.capture.cameras[cam].camera, so, &img[k], &st);
      db[k] = psnr(to_rgb8(img[k]), in.rgb, mask);
    }
    const double between =
        psnr(to_rgb8(img[1]), to_rgb8(img[0]), std::vector<uint8_t>(mask.size(), 1));
    std::printf(
        "[ figures  ] cam%d from all cameras: %.3f dB lossless, %.3f dB lossy; the two renders "
        "%.1f dB apart\n",
        cam, db[0], db[1], between);
    EXPECT_LE(std::abs(db[1] - db[0]), 0.5);
  }
  const Camera mid = halfway(synth.capture.cameras[1].camera, synth.capture.cameras[2].camera);
  Image img[2];
  size_t covered[2] = {0, 0};
  for (int k = 0; k < 2; ++k) {
    SplatStats st;
    splat_render(samples[k], mid, so, &img[k], &st);
    for (size_t i = 0; i < img[k].rgba.size() / 4; ++i) covered[k] += img[k].rgba[4 * i + 3] > 0.5f;
  }
  const double mid_db =
      psnr(to_rgb8(img[1]), to_rgb8(img[0]), std::vector<uint8_t>(img[0].rgba.size() / 4, 1));
  std::printf(
      "[ figures  ] a view between cam1 and cam2: %zu / %zu pixels covered, lossy vs lossless %.1f "
      "dB\n",
      covered[1], covered[0], mid_db);
  EXPECT_NEAR(double(covered[1]), double(covered[0]), 0.001 * covered[0]);
  EXPECT_GE(mid_db, 40.0);
}

// A virtual camera halfway between two capture cameras: the view weighting and the
// free-space rule of render/splat.h, which decide per pixel which cameras' samples
// count, open no holes: coverage of the pixels whose surface some capture camera saw
// is that of the plain blend (no view weighting), and above 98.5 %. (The 1 % neither
// covers is the same with and without view weighting; it was not traced further.)
TEST(Splat, AViewBetweenCamerasHasNoHoles) {
  FourCameras four;
  ASSERT_NO_FATAL_FAILURE(four_cameras(1, 0, &four));
  const test::SynthStore& synth = *four.synth;
  const std::vector<SliceSample>& samples = four.samples;
  const Camera view = halfway(synth.capture.cameras[1].camera, synth.capture.cameras[2].camera);
  SplatOptions so;
  Image plain, img;
  SplatStats st;
  splat_render(samples, view, so, &plain, &st);
  for (const CaptureCamera& cc : synth.capture.cameras)
    so.camera_centres.push_back(cc.camera.centre());
  splat_render(samples, view, so, &img, &st);
  // Ground truth: the scene ray-cast through each pixel, kept where a capture camera
  // sees the same point within ingest's grazing limit (80 degrees; the rest is
  // disocclusion, or walls no camera kept, which no renderer can fill).
  size_t seen = 0, covered = 0, covered_plain = 0;
  for (int y = 2; y + 2 < view.height; ++y) {
    for (int x = 2; x + 2 < view.width; ++x) {
      const Eigen::Vector3d origin = view.centre();
      const Eigen::Vector3d dir =
          (view.R.transpose() * view.K.inverse() * Eigen::Vector3d(x, y, 1)).normalized();
      double t = 0, n[3], a[3];
      if (synth_trace(0.0, origin.data(), dir.data(), &t, n, a) == 0) continue;
      const Eigen::Vector3d hit = origin + t * dir;
      bool by_some = false;
      for (const CaptureCamera& cc : synth.capture.cameras) {
        const Eigen::Vector3d from = cc.camera.centre(), to = (hit - from).normalized();
        double tc = 0;
        if (synth_trace(0.0, from.data(), to.data(), &tc, n, a) != 0 &&
            std::abs(tc - (hit - from).norm()) < 0.01 &&
            std::abs(to.dot(Eigen::Vector3d(n[0], n[1], n[2]))) > std::cos(80 * M_PI / 180)) {
          by_some = true;
          break;
        }
      }
      if (!by_some) continue;
      ++seen;
      const size_t i = static_cast<size_t>(y) * view.width + x;
      covered += img.rgba[4 * i + 3] > 0.5f;
      covered_plain += plain.rgba[4 * i + 3] > 0.5f;
    }
  }
  std::printf(
      "[ figures  ] view halfway between cam1 and cam2: %zu of %zu pixels seen by a capture camera "
      "covered "
      "(%.3f%%; the plain blend %.3f%%)\n",
      covered, seen, 100.0 * covered / seen, 100.0 * covered_plain / seen);
  ASSERT_GT(seen, static_cast<size_t>(view.width * view.height / 2));
  EXPECT_GE(covered + seen / 1000, covered_plain);
  EXPECT_GT(double(covered) / seen, 0.985);
}

// The MSR Breakdancers sample (shared/data): its capture, and frame 0 of cam0 as slice
// samples (back-projected, Eq. 1-2).
// slope_window: BackprojectOptions' (0 here is the central difference; ingest makes it
// 6 for this footage).
void msr_frame0(int camera, Capture* cap, FrameImages* im, std::vector<SliceSample>* samples,
                int slope_window = 0,
                BackprojectOptions::Grazing grazing = BackprojectOptions::Grazing::kDrop) {
  MsrImportOptions mo;
  mo.calib_path =
      test::shared_data() + "/msr_breakdancers_2cam/calibParams-breakdancers-cam0-cam1.txt";
  ASSERT_TRUE(import_msr(mo, cap).is_ok());
  ASSERT_TRUE(load_camera_frame(*cap, camera, 0, im).is_ok());
  std::vector<Hypersurfel> surfels;
  BackprojectStats bs;
  BackprojectOptions bo;
  bo.slope_window = slope_window;
  bo.grazing = grazing;
  backproject_view(cap->cameras[camera].camera, static_cast<uint16_t>(camera), *im, true, 0.0f, bo,
                   &surfels, &bs);
  const Hyperslice slice = Hyperslice::time_range(0, 0, cap->fps);
  const size_t first = samples->size();
  samples->resize(first + surfels.size());
  for (size_t i = 0; i < surfels.size(); ++i)
    slice.project(surfels[i], 1.0 / cap->fps, &(*samples)[first + i]);
}

void msr_cam0_frame0(Capture* cap, FrameImages* im0, std::vector<SliceSample>* samples) {
  msr_frame0(0, cap, im0, samples);
}

// Real footage: MSR cam1 rendered from both cameras' samples against its own alone, over
// the pixels both cover (issue 11: about 5 dB below before the view weighting; the
// target is within 1 dB).
TEST(Splat, RealCameraFromAllViewsKeepsItsOwnSamplesQuality) {
  Capture cap;
  FrameImages im0, im1;
  std::vector<SliceSample> own, all;
  const int window = default_slope_window(true);  // as ingest back-projects this footage
  ASSERT_NO_FATAL_FAILURE(msr_frame0(1, &cap, &im1, &own, window));
  ASSERT_NO_FATAL_FAILURE(msr_frame0(0, &cap, &im0, &all, window));
  all.insert(all.end(), own.begin(), own.end());
  const Camera& cam1 = cap.cameras[1].camera;
  SplatOptions so;
  for (const CaptureCamera& cc : cap.cameras) so.camera_centres.push_back(cc.camera.centre());
  Image from_all, from_own;
  SplatStats st;
  splat_render(all, cam1, so, &from_all, &st);
  splat_render(own, cam1, so, &from_own, &st);
  std::vector<uint8_t> both(im1.depth.size());
  for (size_t i = 0; i < both.size(); ++i) {
    both[i] =
        im1.depth[i] > 0 && from_all.rgba[4 * i + 3] > 0.5f && from_own.rgba[4 * i + 3] > 0.5f;
  }
  const double all_db = psnr(to_rgb8(from_all), im1.rgb, both),
               own_db = psnr(to_rgb8(from_own), im1.rgb, both);
  std::printf(
      "[ figures  ] MSR cam1 from both cameras %.2f dB, from its own samples %.2f dB (%zu "
      "pixels)\n",
      all_db, own_db, static_cast<size_t>(std::count(both.begin(), both.end(), 1)));
  EXPECT_GE(all_db, own_db - 1.0);
  EXPECT_GE(own_db, 45.0);
}

// Real footage: MSR's floor and back wall, 8-bit depth terraces fitted over the slope
// window, are steeper than 80 degrees to the cameras in streaks. Dropped, they left
// streaks of holes in every view; kept with their footprint turned to 80 degrees
// (`--grazing clamp`, ingest/backproject.h) the views are closed (issue 11), and the
// pixels both renders cover are not worse.
TEST(Splat, RealWallsSeenSteeplyAreClosedNotStreakedWithHoles) {
  const int window = default_slope_window(true);
  double coverage[2], db[2];
  std::vector<uint8_t> covered[2];
  Capture cap;
  FrameImages im0, im1;
  Image img[2];
  for (int k = 0; k < 2; ++k) {
    const auto grazing =
        k ? BackprojectOptions::Grazing::kClamp : BackprojectOptions::Grazing::kDrop;
    std::vector<SliceSample> all;
    ASSERT_NO_FATAL_FAILURE(msr_frame0(1, &cap, &im1, &all, window, grazing));
    ASSERT_NO_FATAL_FAILURE(msr_frame0(0, &cap, &im0, &all, window, grazing));
    SplatOptions so;
    for (const CaptureCamera& cc : cap.cameras) so.camera_centres.push_back(cc.camera.centre());
    SplatStats st;
    splat_render(all, cap.cameras[1].camera, so, &img[k], &st);
    covered[k].assign(im1.depth.size(), 0);
    size_t valid = 0, n = 0;
    for (size_t i = 0; i < im1.depth.size(); ++i) {
      valid += im1.depth[i] > 0;
      covered[k][i] = im1.depth[i] > 0 && img[k].rgba[4 * i + 3] > 0.5f;
      n += covered[k][i];
    }
    coverage[k] = double(n) / valid;
  }
  std::vector<uint8_t> both(covered[0].size());
  for (size_t i = 0; i < both.size(); ++i) both[i] = covered[0][i] && covered[1][i];
  for (int k = 0; k < 2; ++k) db[k] = psnr(to_rgb8(img[k]), im1.rgb, both);
  std::printf(
      "[ figures  ] MSR cam1 from both cameras: %.2f %% of its pixels covered with steep surfaces "
      "dropped, "
      "%.2f %% kept at 80 degrees; over the pixels both cover %.3f / %.3f dB\n",
      100 * coverage[0], 100 * coverage[1], db[0], db[1]);
  EXPECT_GE(coverage[1], 0.995);
  EXPECT_GE(coverage[1], coverage[0] + 0.02);
  EXPECT_GE(db[1], db[0] - 0.1);
}

TEST(Splat, HeldBackRealCameraBeatsANearestPointForwardWarp) {
  Capture cap;
  FrameImages im0, im1;
  std::vector<SliceSample> samples;
  ASSERT_NO_FATAL_FAILURE(msr_cam0_frame0(&cap, &im0, &samples));
  ASSERT_TRUE(load_camera_frame(cap, 1, 0, &im1).is_ok());
  const Camera& cam1 = cap.cameras[1].camera;
  PointWarp pw;
  forward_warp(samples, cam1, &pw);
  const std::vector<uint8_t>& seen = pw.hit;
  const std::vector<uint8_t>& warp = pw.rgb;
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
  std::printf(
      "[ figures  ] MSR cam1 from cam0: EWA splatting %.2f dB, nearest-point forward warp %.2f dB "
      "(%zu pixels, %zu of them cracks in the warp)\n",
      splat_db, warp_db, static_cast<size_t>(std::count(mask.begin(), mask.end(), 1)), cracks);
  EXPECT_GT(splat_db, warp_db);
}

// A capture camera's depth_error widens a sample's footprint along its capture ray as
// the view sees it: from a view 0.5 m to the capture camera's side (a horizontal
// epipolar line) a 1-pixel sample at 2 m with 2 % depth error spreads across about 1.4 px
// more sigma in columns and not at all in rows; at the capture camera's own view, where
// the ray is a point, the render is as without it, and so is a sample pasted from
// another store (no capture camera of this one saw it).
TEST(Splat, DepthErrorSpreadsASampleAlongItsCaptureRayAsTheViewSeesIt) {
  const Camera own = pinhole(
      200, 200, 40,
      look_at(0, Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, -1, 0)));
  const Camera side = pinhole(200, 200, 40,
                              look_at(0, Eigen::Vector3d(0.5, 0, 0), Eigen::Vector3d(0.5, 0, 1),
                                      Eigen::Vector3d(0, -1, 0)));
  const double f = own.K(0, 0);
  SliceSample a{};
  a.position[2] = 2.0f;
  a.cov[0] = a.cov[3] = static_cast<float>(std::pow(2.0 / f, 2));  // 1 px
  a.colour[0] = a.colour[1] = a.colour[2] = 200;
  SplatOptions plain, spread;
  plain.camera_centres = spread.camera_centres = {Eigen::Vector3d(0, 0, 0)};
  spread.depth_error = {0.02};
  // Pixels with any coverage along the row and the column through the splat's centre.
  auto extent = [](const Image& im, double u, double v) {
    int across = 0, down = 0;
    for (int x = 0; x < im.width; ++x)
      across += im.rgba[4 * (static_cast<size_t>(std::lround(v)) * im.width + x) + 3] > 0;
    for (int y = 0; y < im.height; ++y)
      down += im.rgba[4 * (static_cast<size_t>(y) * im.width + std::lround(u)) + 3] > 0;
    return std::pair<int, int>(across, down);
  };
  double u = 0, v = 0, d = 0;
  ASSERT_TRUE(side.project(Eigen::Vector3d(0, 0, 2), &u, &v, &d));
  Image im[4];
  splat_render({a}, side, plain, &im[0], nullptr);
  splat_render({a}, side, spread, &im[1], nullptr);
  splat_render({a}, own, plain, &im[2], nullptr);
  splat_render({a}, own, spread, &im[3], nullptr);
  const auto [w0, h0] = extent(im[0], u, v);
  const auto [w1, h1] = extent(im[1], u, v);
  // sigma_u^2 = 0.35^2 + 0.1 without; + (0.02 f 0.5 2 / 2^2)^2 with (J r = f b z / z^2).
  const double s0 = std::sqrt(0.35 * 0.35 + 0.1),
               s1 = std::sqrt(s0 * s0 + std::pow(0.02 * f * 0.5 * 2 / 4, 2));
  std::printf(
      "[ figures  ] a 1-px sample seen 0.5 m aside: %d x %d px covered, with 2 %% depth error %d x "
      "%d "
      "(cutoff widths %.1f / %.1f px)\n",
      w0, h0, w1, h1, 2 * 2.5 * s0, 2 * 2.5 * s1);
  EXPECT_NEAR(w0, 2 * 2.5 * s0, 1.0);
  EXPECT_NEAR(w1, 2 * 2.5 * s1, 1.0);
  EXPECT_EQ(h1, h0) << "the epipolar line is horizontal";
  float worst = 0;
  for (size_t i = 0; i < im[2].rgba.size(); ++i)
    worst = std::max(worst, std::abs(im[2].rgba[i] - im[3].rgba[i]));
  EXPECT_LT(worst, 1e-6f) << "the capture camera's own view";
  // An object turned 90 degrees about x around the sample (a ball's footprint, the same
  // turned): its capture ray is vertical where it stands now, and so is its spread.
  SliceSample ball = a;
  ball.cov[5] = ball.cov[0];
  ball.object = 1;
  Eigen::Matrix4d back =
      Eigen::Matrix4d::Identity();  // now -> captured: turned back, about (0, 0, 2)
  back.topLeftCorner<3, 3>() =
      Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  back.topRightCorner<3, 1>() =
      Eigen::Vector3d(0, 0, 2) - back.topLeftCorner<3, 3>() * Eigen::Vector3d(0, 0, 2);
  plain.object_to_capture = spread.object_to_capture = {Eigen::Matrix4d::Identity(), back};
  splat_render({ball}, side, plain, &im[0], nullptr);
  splat_render({ball}, side, spread, &im[1], nullptr);
  const auto [bw0, bh0] = extent(im[0], u, v);
  const auto [bw1, bh1] = extent(im[1], u, v);
  std::printf(
      "[ figures  ] the same turned 90 degrees about x: %d x %d px, with the depth error %d x %d\n",
      bw0, bh0, bw1, bh1);
  // (The centre row is half a pixel off the splat's centre, where a taller ellipse is a
  // little wider: at most a pixel.)
  EXPECT_LE(bw1, bw0 + 1) << "its capture ray is vertical now";
  EXPECT_GE(bh1, bh0 + 10);
  // Pasted from another store: object_to_capture all zeros, no capture ray known.
  a.object = 1;
  spread.object_to_capture = {Eigen::Matrix4d::Identity(), Eigen::Matrix4d::Zero()};
  plain.object_to_capture = spread.object_to_capture;
  splat_render({a}, side, plain, &im[0], nullptr);
  splat_render({a}, side, spread, &im[1], nullptr);
  EXPECT_EQ(im[0].rgba, im[1].rgba);
}

// Real footage: MSR's 8-bit stereo depth is uncertain by about 1 % (hv capture
// import-msr writes depth_error = 0.01). Spreading cam0's samples by it raises cam1 seen
// from cam0 alone (issue 11: +4.85 dB over the forward warp through ingest), and leaves
// cam0's own view as it was.
TEST(Splat, RealDepthErrorRaisesAHeldBackViewAndLeavesTheOwnViewAsItWas) {
  Capture cap;
  FrameImages im0, im1;
  std::vector<SliceSample> samples;
  ASSERT_NO_FATAL_FAILURE(msr_frame0(0, &cap, &im0, &samples, default_slope_window(true)));
  ASSERT_TRUE(load_camera_frame(cap, 1, 0, &im1).is_ok());
  EXPECT_EQ(cap.cameras[0].camera.depth_error, 0.01) << "import-msr's";
  SplatOptions plain, spread;
  for (const CaptureCamera& cc : cap.cameras) {
    plain.camera_centres.push_back(cc.camera.centre());
    spread.depth_error.push_back(cc.camera.depth_error);
  }
  spread.camera_centres = plain.camera_centres;
  double db[2][2];  // [view: cam1, cam0][plain, spread]
  for (int view = 0; view < 2; ++view) {
    const Camera& cam = cap.cameras[1 - view].camera;
    const FrameImages& truth = view ? im0 : im1;
    Image img[2];
    splat_render(samples, cam, plain, &img[0], nullptr);
    splat_render(samples, cam, spread, &img[1], nullptr);
    std::vector<uint8_t> both(truth.depth.size());
    for (size_t i = 0; i < both.size(); ++i) {
      both[i] =
          truth.depth[i] > 0 && img[0].rgba[4 * i + 3] > 0.5f && img[1].rgba[4 * i + 3] > 0.5f;
    }
    for (int k = 0; k < 2; ++k) db[view][k] = psnr(to_rgb8(img[k]), truth.rgb, both);
  }
  std::printf(
      "[ figures  ] MSR from cam0's samples: cam1 %.3f dB, with 1 %% depth error %.3f dB; cam0 "
      "itself "
      "%.3f / %.3f dB\n",
      db[0][0], db[0][1], db[1][0], db[1][1]);
  // +0.33 dB when the visible surface was a splat's 1-sigma core (30.979 -> 31.306 dB);
  // from 2 sigma (surface_radius) cam1 without the depth error rose to 31.116 dB and the
  // depth error still adds +0.21 (31.327 dB).
  EXPECT_GE(db[0][1], db[0][0] + 0.15);
  EXPECT_NEAR(db[1][1], db[1][0], 0.005);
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
  std::printf(
      "[ figures  ] MSR cam0 from its own samples, PNG: mean brightness error by alpha band "
      "(levels): "
      "<0.25 %+.1f (%d px), <0.5 %+.1f (%d), <0.75 %+.1f (%d), <1 %+.1f (%d), 1 %+.1f (%d)\n",
      err[0], n[0], err[1], n[1], err[2], n[2], err[3], n[3], err[4], n[4]);
  ASSERT_GT(n[4], cam0.width * cam0.height / 2);
  for (int b = 0; b < 4; ++b) {
    ASSERT_GT(n[b], 100) << "band " << b << ": too few pixels to measure";
    EXPECT_LT(std::abs(err[b] - err[4]), 2.0) << "band " << b;  // the target
  }
}

// Frame 0's time slice of a synthetic store.
void frame0_samples(const test::SynthStore& synth, std::vector<SliceSample>* samples) {
  std::unique_ptr<Store> store;
  ASSERT_TRUE(
      Store::open(Env::posix(), synth.store, OpenMode::kReadOnly, 64 << 20, &store).is_ok());
  ASSERT_TRUE(read_slice(*store, Hyperslice::time_range(0, 0, 25), 0, samples, nullptr).is_ok());
}

// colour_power sharpens colour alone: alpha (coverage, matting), depth and labels are
// the same bits as with colour blended by the footprint's weights, and colour differs.
TEST(Splat, ColourPowerChangesColourButNotCoverageOrDepth) {
  test::SynthStore synth(test::small_synth(1));
  std::vector<SliceSample> samples;
  ASSERT_NO_FATAL_FAILURE(frame0_samples(synth, &samples));
  SplatOptions plain;  // view-weighted, as render.splat renders a capture
  for (const CaptureCamera& cc : synth.capture.cameras)
    plain.camera_centres.push_back(cc.camera.centre());
  plain.colour_power = 1.0;
  const Camera& cam = synth.capture.cameras[1].camera;
  Image a;
  splat_render(samples, cam, plain, &a, nullptr);
  // 1.25 is a multiple of 1/4 (its weights come from one exp), 1.3 is not (two).
  for (double power : {1.25, 1.3}) {
    SplatOptions sharp = plain;
    sharp.colour_power = power;
    Image b;
    splat_render(samples, cam, sharp, &b, nullptr);
    size_t colour_differs = 0;
    for (size_t i = 0; i < a.z.size(); ++i) {
      ASSERT_EQ(a.rgba[4 * i + 3], b.rgba[4 * i + 3])
          << "alpha at pixel " << i << ", colour_power " << power;
      for (int k = 0; k < 3; ++k) colour_differs += a.rgba[4 * i + k] != b.rgba[4 * i + k];
    }
    EXPECT_EQ(a.z, b.z) << "colour_power " << power;
    EXPECT_EQ(a.id, b.id) << "colour_power " << power;
    EXPECT_GT(colour_differs, a.z.size() / 10) << "colour_power " << power;
  }
}

// A SplatScratch kept across renders (as the job runner keeps one a unit in flight) gives
// the frames fresh memory gives, also after a larger render left more behind in it.
TEST(Splat, AReusedScratchRendersTheSameFrames) {
  test::SynthStore synth(test::small_synth(1));
  std::vector<SliceSample> all, half;
  ASSERT_NO_FATAL_FAILURE(frame0_samples(synth, &all));
  for (size_t i = 0; i < all.size(); i += 2) half.push_back(all[i]);
  SplatScratch scratch;
  for (int cam : {0, 1}) {
    for (const std::vector<SliceSample>* samples : {&all, &half}) {
      Image fresh, reused;
      splat_render(*samples, synth.capture.cameras[cam].camera, SplatOptions{}, &fresh, nullptr);
      splat_render(*samples, synth.capture.cameras[cam].camera, SplatOptions{}, &reused, nullptr,
                   &scratch);
      EXPECT_EQ(fresh.rgba, reused.rgba)
          << "camera " << cam << ", " << samples->size() << " samples";
      EXPECT_EQ(fresh.z, reused.z);
      EXPECT_EQ(fresh.id, reused.id);
    }
  }
}

TEST(Splat, OneAndManyThreadsRenderBitIdenticalFrames) {
  test::SynthStore synth(test::small_synth(1));
  std::vector<SliceSample> samples;
  ASSERT_NO_FATAL_FAILURE(frame0_samples(synth, &samples));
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

// An image wider than 65,535 pixels takes the splatter's general path for the cores (their
// box is the cutoff's, Projected::core holds 16 bits): its first columns are the same
// bits as the same view at its own 160 columns, view-weighted and plain.
TEST(Splat, AnImageWiderThanSixteenBitsRendersItsColumnsAsANarrowOne) {
  test::SynthStore synth(test::small_synth(1));
  std::vector<SliceSample> samples;
  ASSERT_NO_FATAL_FAILURE(frame0_samples(synth, &samples));
  Camera narrow = synth.capture.cameras[1].camera, wide = narrow;
  wide.width = 70000;
  for (bool weighted : {false, true}) {
    SplatOptions o;
    if (weighted) {
      for (const CaptureCamera& c : synth.capture.cameras)
        o.camera_centres.push_back(c.camera.centre());
    }
    Image a, b;
    splat_render(samples, narrow, o, &a, nullptr);
    splat_render(samples, wide, o, &b, nullptr);
    size_t drawn = 0, differ = 0;
    for (int y = 0; y < narrow.height; ++y) {
      for (int x = 0; x < narrow.width; ++x) {
        const size_t i = static_cast<size_t>(y) * narrow.width + x,
                     j = static_cast<size_t>(y) * wide.width + x;
        drawn += a.rgba[4 * i + 3] > 0;
        differ += std::memcmp(&a.rgba[4 * i], &b.rgba[4 * j], 4 * sizeof(float)) != 0 ||
                  a.z[i] != b.z[j] || a.id[i] != b.id[j];
      }
    }
    EXPECT_GT(drawn, size_t(narrow.width) * narrow.height / 2) << weighted;
    EXPECT_EQ(differ, 0u) << (weighted ? "view-weighted" : "plain");
  }
}

TEST(Splat, MattingFadesSilhouettesOverTheBackground) {
  // Two parallel layers: a small square in front of a large one. The front square's
  // edge samples are boundary-flagged; with matting their pixels mix both colours.
  auto layer = [](float z, int half_steps, uint8_t grey, bool flag_edges,
                  std::vector<SliceSample>* out) {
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
  Camera cam = pinhole(
      200, 200, 40,
      look_at(0, Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, -1, 0)));
  SplatOptions on, off;
  off.boundary_alpha = 1.0;
  Image a, b;
  splat_render(s, cam, on, &a, nullptr);
  splat_render(s, cam, off, &b, nullptr);
  double u, v, d;
  ASSERT_TRUE(
      cam.project(Eigen::Vector3d(0.2, 0.0, 1.0), &u, &v, &d));  // the front square's right edge
  const size_t edge = static_cast<size_t>(std::lround(v)) * 200 + std::lround(u);
  const size_t centre = 100 * 200 + 100;
  EXPECT_EQ(a.id[centre], 250u);
  EXPECT_NEAR(a.rgba[4 * centre + 3], 1.0f, 1e-3);
  const int grey_on = a.srgb8(edge, 0), grey_off = b.srgb8(edge, 0);
  std::printf(
      "[ figures  ] silhouette pixel grey: %d with matting, %d without (front 250, back 20)\n",
      grey_on, grey_off);
  EXPECT_LT(grey_on, grey_off - 20) << "matting blends the edge with the background";
  EXPECT_GT(grey_on, 20 + 20);
  EXPECT_NEAR(a.rgba[4 * edge + 3], 1.0f, 1e-3) << "front over an opaque back stays opaque";
}

// A cutout (draw_selection) keeps the rest of the scene as evidence of free space: where
// another camera's samples of the selected object overshoot its silhouette (stereo
// depth fattens edges), the camera whose view is rendered saw the wall through those
// pixels, so they stay empty, as in its image; the wall itself is never drawn.
TEST(Splat, ACutoutAtACaptureCameraKeepsItsFreeSpace) {
  const float step = 0.01f;
  auto sample = [&](float x, float y, float z, uint16_t camera, uint32_t selection) {
    SliceSample s{};
    s.position[0] = x, s.position[1] = y, s.position[2] = z;
    s.cov[0] = s.cov[3] = z * z * step * step;
    s.colour[0] = s.colour[1] = s.colour[2] = selection ? 250 : 20;
    s.camera = camera;
    s.selection = selection;
    return s;
  };
  std::vector<SliceSample> s;
  for (int i = -20; i <= 20; ++i) {  // the selected square, 0.4 m at 1 m, seen by camera 0
    for (int j = -20; j <= 20; ++j) s.push_back(sample(i * step, j * step, 1.0f, 0, 1));
  }
  for (int i = 21; i <= 23; ++i) {  // camera 1's samples of it, 3 cm past its right edge
    for (int j = -20; j <= 20; ++j) s.push_back(sample(i * step, j * step, 1.0f, 1, 1));
  }
  for (int i = -100; i <= 100; ++i) {  // the wall at 2 m, where camera 0 sees it
    for (int j = -100; j <= 100; ++j) {
      if (std::abs(i) > 41 || std::abs(j) > 41) s.push_back(sample(i * step, j * step, 2.0f, 0, 0));
    }
  }
  Camera cam = pinhole(
      200, 200, 40,
      look_at(0, Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, -1, 0)));
  SplatOptions o;
  o.camera_centres = {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.3, 0, 0)};
  std::vector<SliceSample> selected;
  for (const SliceSample& x : s) {
    if (x.selection) selected.push_back(x);
  }
  Image alone, cutout;
  splat_render(selected, cam, o, &alone, nullptr);
  o.draw_selection = 1;
  splat_render(s, cam, o, &cutout, nullptr);
  auto pixel = [&](double x, double z) {
    double u, v, d;
    EXPECT_TRUE(cam.project(Eigen::Vector3d(x, 0.0, z), &u, &v, &d));
    return static_cast<size_t>(std::lround(v)) * 200 + std::lround(u);
  };
  const size_t centre = pixel(0, 1), overshoot = pixel(0.22, 1), wall = pixel(0.8, 2);
  std::printf(
      "[ figures  ] alpha at the overshoot: %.3f alone, %.3f with the free-space evidence\n",
      alone.rgba[4 * overshoot + 3], cutout.rgba[4 * overshoot + 3]);
  EXPECT_GT(alone.rgba[4 * overshoot + 3], 0.9f) << "the selected samples alone draw the overshoot";
  EXPECT_LT(cutout.rgba[4 * overshoot + 3], 0.05f) << "camera 0 saw the wall there";
  EXPECT_NEAR(cutout.rgba[4 * centre + 3], 1.0f, 1e-3);
  EXPECT_EQ(cutout.rgba[4 * wall + 3], 0.0f) << "the evidence is never drawn";
  // Left of the centre nothing is carved, but for the faintest fringe of the square's
  // corners (alpha < 0.25 alone): there camera 0, whose view this is, saw the wall past
  // the square's tail, and the second rule leaves it empty as camera 0's image is.
  for (size_t i = 0; i < alone.rgba.size(); ++i) {
    const size_t px = i / 4;
    if (alone.rgba[i] != cutout.rgba[i] && px % 200 < 100 && alone.rgba[4 * px + 3] >= 0.25f) {
      ADD_FAILURE() << "pixel " << px << " differs where no evidence applies";
      break;
    }
  }
}

// At a capture camera's own view a cutout shows that camera's samples of the selection,
// as its image would be cut (docs/rendering.md, "Cutouts"): another camera's selected
// samples draw nothing where this camera saw the same surface unselected (the rest of
// the scene shares the pixels of the surface it lies on), nor where this camera saw
// through to the wall past the reach of their footprints' cores. From a view far from
// this camera, where its lines of sight say nothing about that space, the footprints stay.
TEST(Splat, ACutoutAtACaptureCameraShowsThatCamerasSelection) {
  const Camera cam = pinhole(
      200, 200, 40,
      look_at(0, Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, -1, 0)));
  const double f = cam.K(0, 0), c = cam.K(0, 2);
  // A sample at camera 0's pixel (u, v) and depth z, with a footprint of `px` pixels.
  auto sample = [&](double u, double v, float z, float px, uint16_t camera, uint32_t selection) {
    SliceSample s{};
    s.position[0] = static_cast<float>((u - c) / f * z),
    s.position[1] = static_cast<float>((v - c) / f * z), s.position[2] = z;
    s.cov[0] = s.cov[3] = static_cast<float>(std::pow(px * z / f, 2));
    s.colour[0] = s.colour[1] = s.colour[2] = selection ? 250 : 20;
    s.camera = camera;
    s.selection = selection;
    return s;
  };
  std::vector<SliceSample> s;
  // An unselected box 0.4 m in front of the square hides columns 80-90 of rows 110-120
  // from camera 0, not from camera 1: a cutout ignores it.
  auto hidden = [](int u, int v) { return u >= 80 && u <= 90 && v >= 110 && v <= 120; };
  for (int v = 70; v <= 130; ++v) {
    for (int u = 70; u <= 130; ++u) {  // selected up to column 100
      s.push_back(hidden(u, v) ? sample(u, v, 0.6f, 1, 0, 0) : sample(u, v, 1.0f, 1, 0, u <= 100));
    }
    // Camera 1's samples of the same surface, its selection reaching 12 columns further.
    for (int u = 72; u <= 112; ++u) s.push_back(sample(u + 0.5, v, 1.0f, 2, 1, 1));
    // And of the left edge, with footprints of 6 pixels (grazing there): cores reach
    // column 68 (1 sigma, 2 px at splat_scale 0.35), the outer footprint column 65.
    s.push_back(sample(70, v, 1.0f, 6 / 0.35f, 1, 1));
  }
  for (int v = 0; v < 200; ++v) {  // the wall at 2 m, where camera 0 sees it
    for (int u = 0; u < 200; ++u) {
      if (u < 70 || u > 130 || v < 70 || v > 130) s.push_back(sample(u, v, 2.0f, 1, 0, 0));
    }
  }
  std::vector<SliceSample> selected;
  for (const SliceSample& x : s) {
    if (x.selection) selected.push_back(x);
  }
  SplatOptions o;
  o.camera_centres = {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.3, 0, 0)};
  auto render = [&](const Camera& view, bool evidence) {
    Image out;
    o.draw_selection = evidence ? 1 : 0;
    splat_render(evidence ? s : selected, view, o, &out, nullptr);
    return out;
  };
  const Image alone = render(cam, false), cutout = render(cam, true);
  auto alpha = [](const Image& im, int u, int v) {
    return im.rgba[4 * (static_cast<size_t>(v) * 200 + u) + 3];
  };
  std::printf(
      "[ figures  ] camera 0's view, alpha alone / as a cutout: its unselected surface under "
      "camera 1's "
      "selection %.3f / %.3f, the wall beside the grazing edge %.3f / %.3f, the selection %.3f / "
      "%.3f\n",
      alpha(alone, 106, 100), alpha(cutout, 106, 100), alpha(alone, 66, 100),
      alpha(cutout, 66, 100), alpha(alone, 85, 100), alpha(cutout, 85, 100));
  EXPECT_GT(alpha(alone, 106, 100), 0.9f) << "camera 1's selection covers it";
  EXPECT_LT(alpha(cutout, 106, 100), 0.05f) << "camera 0 saw it unselected";
  EXPECT_GT(alpha(alone, 66, 100), 0.5f) << "the outer footprints cover it";
  EXPECT_EQ(alpha(cutout, 66, 100), 0.0f) << "camera 0 saw the wall through it";
  EXPECT_NEAR(alpha(cutout, 85, 100), 1.0f, 1e-3);
  EXPECT_NEAR(alpha(cutout, 85, 115), 1.0f, 1e-3) << "camera 1's selection behind the box";
  for (int u = 60; u < 140; ++u) {  // along a row, every pixel is camera 0's selection
    EXPECT_EQ(alpha(cutout, u, 100) >= 0.5f, u >= 70 && u <= 100) << "column " << u;
  }
  // A view 0.6 m to the side, turned to the square: camera 0's sight lines through the
  // wall pixels beside the edge pass metres from the footprints there. Along the row
  // through the square's centre, every pixel left of where the edge's cores end (column
  // 68 of camera 0) that the footprints cover is drawn as they are.
  const Camera side = pinhole(
      200, 200, 40,
      look_at(0, Eigen::Vector3d(-0.6, 0, 0), Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, -1, 0)));
  const Image side_alone = render(side, false), side_cutout = render(side, true);
  double u = 0, v = 0, d = 0;
  ASSERT_TRUE(side.project(Eigen::Vector3d((68 - c) / f, 0, 1), &u, &v, &d));
  const int sv = static_cast<int>(std::lround(v));
  int covered = 0;
  for (int x = 0; x < std::floor(u); ++x) {
    if (alpha(side_alone, x, sv) < 0.5f) continue;
    ++covered;
    EXPECT_EQ(alpha(side_cutout, x, sv), alpha(side_alone, x, sv))
        << "camera 0 says nothing about that space: column " << x;
  }
  std::printf(
      "[ figures  ] the side view: %d pixels of the row beside the edge covered by the footprints "
      "alone, as "
      "they are in the cutout\n",
      covered);
  EXPECT_GE(covered, 3);
}

// Samples just in front of the camera plane project far outside the image, beyond
// int's range (u ~ 1.4e10 px here): they are culled, and the rest of the frame is the
// same bits as without them.
TEST(Splat, SamplesAtTheCameraPlaneFarOffScreenAreCulled) {
  std::vector<SliceSample> s;
  for (int i = -10; i <= 10; ++i) {
    for (int j = -10; j <= 10; ++j) {
      SliceSample a{};
      a.position[0] = i * 0.01f;
      a.position[1] = j * 0.01f;
      a.position[2] = 1.0f;
      a.cov[0] = a.cov[3] = 1e-4f;
      a.colour[0] = a.colour[1] = a.colour[2] = 200;
      s.push_back(a);
    }
  }
  const Camera cam = pinhole(
      200, 200, 40,
      look_at(0, Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, -1, 0)));
  std::vector<SliceSample> with = s;
  for (float x : {-100.0f, 100.0f}) {
    for (float y : {-100.0f, 0.0f, 100.0f}) {
      SliceSample far = s[0];
      far.position[0] = x;
      far.position[1] = y;
      far.position[2] = 2e-6f;  // 2 um in front of the camera
      with.push_back(far);
    }
  }
  Image a, b;
  SplatStats st;
  splat_render(s, cam, SplatOptions{}, &a, nullptr);
  splat_render(with, cam, SplatOptions{}, &b, &st);
  EXPECT_EQ(st.culled, 6u);
  EXPECT_EQ(a.rgba, b.rgba);
  EXPECT_EQ(a.z, b.z);
  EXPECT_GT(std::count_if(a.z.begin(), a.z.end(), [](float z) { return z > 0; }), 100);
}

}  // namespace
}  // namespace hv
