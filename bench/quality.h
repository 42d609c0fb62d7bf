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

// One camera's figures; PSNR over 8-bit sRGB RGB, SSIM on luma.
struct QualityRow {
  std::string camera;
  size_t valid_px = 0;       // pixels of the camera with depth (the surface it measured)
  double coverage = 0;       // share of them the leave-one-out render covers (alpha > 0.5)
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
};

struct QualityOptions {
  int frame = -1;      // -1: the capture's first frame
  SplatOptions splat;  // camera_centres are filled per run
  bool view_dependent = true;
  IngestOptions ingest;
  TileCodec codec = TileCodec::kZstd;  // of the stores the samples go through
};

// scratch: a folder for the temporary stores (emptied and reused).
Status leave_one_out(const Capture& capture, const QualityOptions& options,
                     const std::string& scratch, std::vector<QualityRow>* rows);

}  // namespace hv::bench
