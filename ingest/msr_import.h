#pragma once
// Importer for the MSR 3D Video dataset layout (Zitnick et al. 2004): a calibParams file
// plus camC/color-camC-fNNN.jpg and camC/depth-camC-fNNN.png. Produces a Capture whose
// cameras use bottom-left image origin and world-z inverse depth (msr-inverse8), the
// dataset's own conventions (shared/data/msr_breakdancers_2cam/README.md).

#include <string>
#include <vector>

#include "ingest/capture.h"
#include "store/base/status.h"

namespace hv {

struct MsrImportOptions {
  std::string calib_path;    // calibParams-*.txt
  std::string image_root;    // folder holding cam0/, cam1/, ... (default: the calib's folder)
  std::vector<int> cameras;  // camera indices to keep; empty = all in the calibration
  int first_frame = -1;      // -1: detect the frames present for every kept camera
  int last_frame = -1;
  double min_z = 44.0;  // Breakdancers; Ballet uses 42 / 130
  double max_z = 120.0;
  double fps = 15.0;
  double units_per_metre = 10.0;  // undocumented by MSR; see docs/format/capture.md
  // Each camera's depth_error: MSR's depth is stereo, 8 bits over inverse depth, about 1 %
  // of the distance (leave-one-out on Breakdancers, 0.5 % to 2 %: docs/rendering.md,
  // "Depth error").
  double depth_error = 0.01;
  std::string colour_pattern = "cam{cam}/color-cam{cam}-f{frame:03}.jpg";
  std::string depth_pattern = "cam{cam}/depth-cam{cam}-f{frame:03}.png";
};

Status import_msr(const MsrImportOptions& options, Capture* out);

}  // namespace hv
