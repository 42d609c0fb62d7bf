// Leave-one-out rendering quality (bench/quality.h).
#include "bench/quality.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "ops/ops.h"
#include "render/image_metrics.h"
#include "render/render.h"

namespace hv::bench {
namespace {

// The capture's `frame` from the cameras `keep` says, ingested into a new store at
// `path`, read back as one time slice.
Status ingest_and_slice(const Capture& capture, const std::vector<bool>& keep, int frame,
                        const QualityOptions& options, const std::string& path, Capture* used,
                        std::vector<SliceSample>* samples) {
  *used = capture;
  used->cameras.clear();
  for (size_t c = 0; c < capture.cameras.size(); ++c) {
    if (keep[c]) used->cameras.push_back(capture.cameras[c]);
  }
  used->first_frame = used->last_frame = frame;
  std::filesystem::remove_all(path);
  std::unique_ptr<Store> store;
  StoreOptions so = store_options_for(capture);
  so.codec = options.codec;
  HV_RETURN_IF_ERROR(Store::create(Env::posix(), path, so, 256 << 20, &store));
  IngestReport report;
  HV_RETURN_IF_ERROR(ingest_capture(*used, store.get(), options.ingest, &report));
  samples->clear();
  return read_slice(*store, Hyperslice::time_range(frame, frame, capture.fps), 0, samples, nullptr);
}

void render(const std::vector<SliceSample>& samples, const Capture& used, const Camera& view,
            const QualityOptions& o, Image* img) {
  SplatOptions so = o.splat;
  so.camera_centres.clear();
  so.depth_error.clear();
  if (o.view_dependent) {
    for (const CaptureCamera& cc : used.cameras) {
      so.camera_centres.push_back(cc.camera.centre());
      so.depth_error.push_back(cc.camera.depth_error);
    }
  }
  SplatStats st;
  splat_render(samples, view, so, img, &st);
}

}  // namespace

Status leave_one_out(const Capture& capture, const QualityOptions& o, const std::string& scratch,
                     std::vector<QualityRow>* rows) {
  if (capture.cameras.size() < 2) {
    return Status::invalid_argument(capture.path + ": leave-one-out needs at least 2 cameras");
  }
  const int frame = o.frame < 0 ? capture.first_frame : o.frame;
  if (frame < capture.first_frame || frame > capture.last_frame) {
    return Status::invalid_argument(
        "frame " + std::to_string(frame) + " is outside the capture's " +
        std::to_string(capture.first_frame) + ".." + std::to_string(capture.last_frame));
  }
  Capture all_used;
  std::vector<SliceSample> all_samples;
  HV_RETURN_IF_ERROR(ingest_and_slice(capture, std::vector<bool>(capture.cameras.size(), true),
                                      frame, o, scratch + "/all", &all_used, &all_samples));
  for (size_t held = 0; held < capture.cameras.size(); ++held) {
    const Camera& view = capture.cameras[held].camera;
    QualityRow row;
    row.camera = view.name;
    FrameImages truth;
    HV_RETURN_IF_ERROR(load_camera_frame(capture, static_cast<int>(held), frame, &truth));
    const size_t n = truth.depth.size();

    std::vector<bool> others(capture.cameras.size(), true), own(capture.cameras.size(), false);
    others[held] = false;
    own[held] = true;
    Capture used;
    std::vector<SliceSample> samples;
    HV_RETURN_IF_ERROR(
        ingest_and_slice(capture, others, frame, o, scratch + "/others", &used, &samples));
    Image img;
    render(samples, used, view, o, &img);
    PointWarp warp;
    forward_warp(samples, view, &warp);
    const std::vector<uint8_t> rgb = to_srgb8_rgb(img);

    // Valid: the camera measured depth there. Compared: also covered by the render and
    // inside the warp's footprint once its one-pixel cracks are closed (5 of 3x3 hit).
    std::vector<uint8_t> covered(n, 0), compared(n, 0);
    size_t hits = 0, cover = 0;
    for (size_t i = 0; i < n; ++i) {
      const bool valid = truth.depth[i] > 0;
      row.valid_px += valid;
      covered[i] = valid && img.rgba[4 * i + 3] > 0.5f;
      cover += covered[i];
      hits += valid && warp.hit[i];
    }
    for (int r = 1; r + 1 < view.height; ++r) {
      for (int c = 1; c + 1 < view.width; ++c) {
        const size_t i = static_cast<size_t>(r) * view.width + c;
        int around = 0;
        for (int dr = -1; dr <= 1; ++dr)
          for (int dc = -1; dc <= 1; ++dc) around += warp.hit[i + dr * view.width + dc];
        compared[i] = covered[i] && around >= 5;
      }
    }
    row.coverage = row.valid_px ? double(cover) / row.valid_px : 0;
    row.warp_coverage = row.valid_px ? double(hits) / row.valid_px : 0;
    row.compared_px = static_cast<size_t>(std::count(compared.begin(), compared.end(), 1));
    row.psnr = psnr_rgb8(rgb, truth.rgb, compared);
    row.warp_psnr = psnr_rgb8(warp.rgb, truth.rgb, compared);
    row.ssim = masked_ssim(rgb, truth.rgb, compared, view.width, view.height);
    row.warp_ssim = masked_ssim(warp.rgb, truth.rgb, compared, view.width, view.height);
    row.psnr_covered = psnr_rgb8(rgb, truth.rgb, covered);

    // The camera from its own samples and from every camera's, over the valid pixels
    // both renders cover: what blending in the other cameras costs at an input view.
    // Against the image as ingest read it (with the camera's colour balance, if any).
    apply_colour_balance(capture.cameras[held], &truth);
    HV_RETURN_IF_ERROR(ingest_and_slice(capture, own, frame, o, scratch + "/own", &used, &samples));
    render(samples, used, view, o, &img);
    const std::vector<uint8_t> own_rgb = to_srgb8_rgb(img);
    for (size_t i = 0; i < n; ++i) covered[i] = truth.depth[i] > 0 && img.rgba[4 * i + 3] > 0.5f;
    render(all_samples, all_used, view, o, &img);
    for (size_t i = 0; i < n; ++i) covered[i] = covered[i] && img.rgba[4 * i + 3] > 0.5f;
    row.own_psnr = psnr_rgb8(own_rgb, truth.rgb, covered);
    row.all_psnr = psnr_rgb8(to_srgb8_rgb(img), truth.rgb, covered);
    rows->push_back(row);
  }
  std::filesystem::remove_all(scratch + "/others");
  std::filesystem::remove_all(scratch + "/own");
  std::filesystem::remove_all(scratch + "/all");
  return Status::ok();
}

}  // namespace hv::bench
