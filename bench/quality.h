#pragma once
// The leave-one-out quality workload of hv_bench (issue 11): for every camera of a
// capture, the other cameras' frame is ingested and rendered into that camera, and the
// render is scored against the camera's real image (PSNR, SSIM, coverage), beside the
// nearest-point forward warp of the same samples and the render of the camera's own
// samples. Works on any capture manifest (docs/rendering.md, "Measuring quality").
#include <string>
#include <vector>

#include "ingest/ingest.h"
#include "render/splat.h"

namespace hv::bench {

// One object's figures in a scored view (captures with ground-truth ids): over the pixels
// whose true id is the object.
struct ObjectQuality {
  uint32_t id = 0;
  size_t valid_px = 0;       // the view's pixels of the object (with depth)
  double coverage = 0;       // share of them the render covers (alpha > 0.5)
  size_t seen_px = 0;        // of them, seen by a camera the render used (seen_by, quality.cpp)
  double coverage_seen = 1;  // share of those the render covers
  size_t compared_px = 0;    // of them, compared (as QualityRow::compared_px)
  double psnr = 0, warp_psnr = 0, ssim = 0;
  // See-through: covered pixels inside the object's true silhouette (beyond a one-pixel
  // rim) whose rendered surface is another object's, more than 5 % farther than the truth.
  size_t wrong_id_px = 0;
};

// One camera's figures; PSNR over 8-bit sRGB RGB, SSIM on luma.
struct QualityRow {
  std::string camera;
  bool truth_view = false;   // a view of QualityOptions::truth_views, rendered from every camera
                             // (own_psnr and all_psnr unset); else a capture camera left out
  size_t valid_px = 0;       // pixels of the camera with depth (the surface it measured)
  double coverage = 0;       // share of them the leave-one-out render covers (alpha > 0.5)
  double coverage_seen = 1;  // share of the valid pixels a camera the render used saw
                             // (reprojected within a pixel and 2 % of depth) that it covers
  double warp_coverage = 0;  // share the forward warp hits
  size_t compared_px = 0;    // covered by the render and by the warp's crack-closed footprint
  double psnr = 0;           // leave-one-out render, over compared_px
  double warp_psnr = 0;      // the forward warp, over compared_px
  double ssim = 0;
  double warp_ssim = 0;
  double psnr_covered = 0;  // the render over every valid pixel it covers
  double own_psnr = 0;      // the camera re-rendered from its own samples, over the valid pixels
                            // both this render and the next cover, against the image as ingest
                            // read it (colour balance applied); the figures above are against
                            // the image as captured
  double all_psnr = 0;  // the camera re-rendered from every camera's samples, over the same pixels
  std::vector<ObjectQuality> objects;  // by id, ascending (ground-truth ids only; else empty)
};

struct QualityOptions {
  int frame = -1;      // -1: the capture's first frame
  SplatOptions splat;  // camera_centres are filled per run
  bool view_dependent = true;
  IngestOptions ingest;
  TileCodec codec = TileCodec::kZstd;  // of the stores the samples go through
  // Not empty: each scored view's render, its truth and the forward warp are written there
  // as PNGs (CAMERA-render.png, CAMERA-truth.png, CAMERA-warp.png), to look at.
  std::string dump_dir;
  // Not null: also score these views (a capture manifest of ground-truth views, as hv synth
  // --truth-views writes), each rendered from every camera of the capture.
  const Capture* truth_views = nullptr;
};

// scratch: a folder for the temporary stores (emptied and reused).
Status leave_one_out(const Capture& capture, const QualityOptions& options,
                     const std::string& scratch, std::vector<QualityRow>* rows);

}  // namespace hv::bench
