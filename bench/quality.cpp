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

// 8-bit RGB (alpha 1) as an Image, for write_png.
Image rgb8_image(const std::vector<uint8_t>& rgb, int width, int height) {
  Image img;
  img.resize(width, height);
  for (size_t i = 0; i < rgb.size() / 3; ++i) {
    for (int c = 0; c < 3; ++c) img.rgba[4 * i + c] = srgb_to_linear(rgb[3 * i + c]);
    img.rgba[4 * i + 3] = 1;
  }
  return img;
}

// A frame's depth as camera z (ingest reads world-z encodings as world z).
void to_camera_z(const CaptureCamera& cc, FrameImages* f) {
  if (!cc.encoding.world_z) return;
  const Camera& cam = cc.camera;
  const double cz = cam.centre().z();
  for (int r = 0; r < f->height; ++r) {
    for (int col = 0; col < f->width; ++col) {
      float& d = f->depth[static_cast<size_t>(r) * f->width + col];
      if (!(d > 0)) continue;
      const double rz = cam.ray(col, cam.v_of_row(r)).z();
      const double z = std::abs(rz) > 1e-12 ? (d - cz) / rz : -1.0;
      d = z > 0 ? static_cast<float>(z) : 0.0f;
    }
  }
}

// The pixels of `view` whose true surface point (from `truth`'s camera-z depth) one of
// the capture cameras `use` says measured at this frame (`frames`: their images, depth
// as camera z): it projects within a pixel of a depth of that camera within 2 % of its
// own. What a render from those cameras can be asked to cover.
std::vector<uint8_t> seen_by(const Capture& capture, const std::vector<FrameImages>& frames,
                             const std::vector<bool>& use, const Camera& view,
                             const FrameImages& truth) {
  const int w = truth.width, h = truth.height;
  std::vector<uint8_t> seen(static_cast<size_t>(w) * h, 0);
  const Eigen::Vector3d c = view.centre();
  for (size_t k = 0; k < capture.cameras.size(); ++k) {
    if (!use[k]) continue;
    const Camera& cam = capture.cameras[k].camera;
    const std::vector<float>& depth = frames[k].depth;
    for (int r = 0; r < h; ++r) {
      for (int col = 0; col < w; ++col) {
        const size_t i = static_cast<size_t>(r) * w + col;
        if (seen[i] || !(truth.depth[i] > 0)) continue;
        const Eigen::Vector3d x = truth.depth[i] * view.ray(col, view.v_of_row(r)) + c;
        double u, v, z;
        if (!cam.project(x, &u, &v, &z)) continue;
        const int pu = static_cast<int>(std::lround(u)),
                  pr = static_cast<int>(std::lround(cam.row_of_v(v)));
        for (int dr = -1; dr <= 1 && !seen[i]; ++dr) {
          for (int dc = -1; dc <= 1 && !seen[i]; ++dc) {
            const int rr = pr + dr, cc = pu + dc;
            if (rr < 0 || rr >= cam.height || cc < 0 || cc >= cam.width) continue;
            const float d = depth[static_cast<size_t>(rr) * cam.width + cc];
            seen[i] = d > 0 && std::abs(d - z) <= 0.02 * z;
          }
        }
      }
    }
  }
  return seen;
}

// Per-object figures of a render against a view's truth (ids, colour, depth).
std::vector<ObjectQuality> score_objects(const FrameImages& truth, const Image& img,
                                         const std::vector<uint8_t>& rgb, const PointWarp& warp,
                                         const std::vector<uint8_t>& compared,
                                         const std::vector<uint8_t>& seen) {
  std::vector<ObjectQuality> out;
  if (truth.ids.empty()) return out;
  const int w = truth.width, h = truth.height;
  std::vector<uint32_t> labels(truth.ids.begin(), truth.ids.end());
  std::sort(labels.begin(), labels.end());
  labels.erase(std::unique(labels.begin(), labels.end()), labels.end());
  for (uint32_t id : labels) {
    if (id == 0) continue;
    ObjectQuality q;
    q.id = id;
    std::vector<uint8_t> mine(truth.ids.size(), 0);
    size_t covered = 0, seen_px = 0, seen_covered = 0;
    for (int r = 0; r < h; ++r) {
      for (int c = 0; c < w; ++c) {
        const size_t i = static_cast<size_t>(r) * w + c;
        if (truth.ids[i] != id || truth.depth[i] <= 0) continue;
        ++q.valid_px;
        const bool cov = img.rgba[4 * i + 3] > 0.5f;
        covered += cov;
        seen_px += seen[i];
        seen_covered += seen[i] && cov;
        mine[i] = compared[i];
        q.compared_px += compared[i];
        // Inside the silhouette (no other true id among the 8 neighbours), a covered pixel
        // showing another object's surface farther than the truth sees through this one.
        bool rim = false;
        for (int dr = -1; dr <= 1 && !rim; ++dr)
          for (int dc = -1; dc <= 1 && !rim; ++dc) {
            const int rr = std::clamp(r + dr, 0, h - 1), cc = std::clamp(c + dc, 0, w - 1);
            rim = truth.ids[static_cast<size_t>(rr) * w + cc] != id;
          }
        if (cov && !rim && img.id[i] != 0 && img.id[i] != id && img.z[i] > 1.05f * truth.depth[i])
          ++q.wrong_id_px;
      }
    }
    q.coverage = q.valid_px ? double(covered) / q.valid_px : 0;
    q.seen_px = seen_px;
    q.coverage_seen = seen_px ? double(seen_covered) / seen_px : 1;
    q.psnr = psnr_rgb8(rgb, truth.rgb, mine);
    q.warp_psnr = psnr_rgb8(warp.rgb, truth.rgb, mine);
    q.ssim = masked_ssim(rgb, truth.rgb, mine, w, h);
    out.push_back(q);
  }
  return out;
}

// Renders `samples` into `view` and scores the render and the forward warp against
// `truth` (depth as camera z; the figures of QualityRow up to psnr_covered, and the
// objects, `seen` the pixels a camera measured); `img` keeps the render.
Status score_view(const std::vector<SliceSample>& samples, const Capture& used, const Camera& view,
                  const FrameImages& truth, const std::vector<uint8_t>& seen,
                  const QualityOptions& o, Image* out, QualityRow* row_out) {
  QualityRow& row = *row_out;
  Image& img = *out;
  const size_t n = truth.depth.size();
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
  size_t seen_px = 0, seen_covered = 0;
  for (size_t i = 0; i < n; ++i) {
    seen_px += seen[i];
    seen_covered += seen[i] && covered[i];
  }
  row.coverage_seen = seen_px ? double(seen_covered) / seen_px : 1;
  row.objects = score_objects(truth, img, rgb, warp, compared, seen);
  if (!o.dump_dir.empty()) {
    std::filesystem::create_directories(o.dump_dir);
    const std::string base = o.dump_dir + "/" + view.name;
    HV_RETURN_IF_ERROR(write_png(img, base + "-render.png"));
    HV_RETURN_IF_ERROR(
        write_png(rgb8_image(truth.rgb, view.width, view.height), base + "-truth.png"));
    HV_RETURN_IF_ERROR(
        write_png(rgb8_image(warp.rgb, view.width, view.height), base + "-warp.png"));
  }
  return Status::ok();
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
  // Every camera's images at the frame, read once: the truth of its own row, and what
  // the cameras measured for the other rows' coverage.
  std::vector<FrameImages> frames(capture.cameras.size());
  for (size_t c = 0; c < capture.cameras.size(); ++c) {
    HV_RETURN_IF_ERROR(load_camera_frame(capture, static_cast<int>(c), frame, &frames[c]));
    to_camera_z(capture.cameras[c], &frames[c]);
  }
  Capture all_used;
  std::vector<SliceSample> all_samples;
  HV_RETURN_IF_ERROR(ingest_and_slice(capture, std::vector<bool>(capture.cameras.size(), true),
                                      frame, o, scratch + "/all", &all_used, &all_samples));
  for (size_t held = 0; held < capture.cameras.size(); ++held) {
    const Camera& view = capture.cameras[held].camera;
    QualityRow row;
    row.camera = view.name;
    FrameImages truth = frames[held];
    const size_t n = truth.depth.size();

    std::vector<bool> others(capture.cameras.size(), true), own(capture.cameras.size(), false);
    others[held] = false;
    own[held] = true;
    Capture used;
    std::vector<SliceSample> samples;
    HV_RETURN_IF_ERROR(
        ingest_and_slice(capture, others, frame, o, scratch + "/others", &used, &samples));
    Image img;
    HV_RETURN_IF_ERROR(score_view(samples, used, view, truth,
                                  seen_by(capture, frames, others, view, truth), o, &img, &row));
    // The camera from its own samples and from every camera's, over the valid pixels
    // both renders cover: what blending in the other cameras costs at an input view.
    // Against the image as ingest read it (with the camera's colour balance, if any).
    apply_colour_balance(capture.cameras[held], &truth);
    HV_RETURN_IF_ERROR(ingest_and_slice(capture, own, frame, o, scratch + "/own", &used, &samples));
    render(samples, used, view, o, &img);
    const std::vector<uint8_t> own_rgb = to_srgb8_rgb(img);
    std::vector<uint8_t> covered(n, 0);
    for (size_t i = 0; i < n; ++i) covered[i] = truth.depth[i] > 0 && img.rgba[4 * i + 3] > 0.5f;
    render(all_samples, all_used, view, o, &img);
    for (size_t i = 0; i < n; ++i) covered[i] = covered[i] && img.rgba[4 * i + 3] > 0.5f;
    row.own_psnr = psnr_rgb8(own_rgb, truth.rgb, covered);
    row.all_psnr = psnr_rgb8(to_srgb8_rgb(img), truth.rgb, covered);
    rows->push_back(row);
  }
  // Views no capture camera had (hv synth --truth-views), from every camera's samples.
  if (o.truth_views) {
    const Capture& tv = *o.truth_views;
    if (frame < tv.first_frame || frame > tv.last_frame) {
      return Status::invalid_argument(tv.path + ": has no frame " + std::to_string(frame));
    }
    for (size_t v = 0; v < tv.cameras.size(); ++v) {
      QualityRow row;
      row.camera = tv.cameras[v].camera.name;
      row.truth_view = true;
      FrameImages truth;
      HV_RETURN_IF_ERROR(load_camera_frame(tv, static_cast<int>(v), frame, &truth));
      to_camera_z(tv.cameras[v], &truth);
      const std::vector<bool> every(capture.cameras.size(), true);
      Image img;
      HV_RETURN_IF_ERROR(score_view(all_samples, all_used, tv.cameras[v].camera, truth,
                                    seen_by(capture, frames, every, tv.cameras[v].camera, truth), o,
                                    &img, &row));
      rows->push_back(row);
    }
  }
  std::filesystem::remove_all(scratch + "/others");
  std::filesystem::remove_all(scratch + "/own");
  std::filesystem::remove_all(scratch + "/all");
  return Status::ok();
}

}  // namespace hv::bench
