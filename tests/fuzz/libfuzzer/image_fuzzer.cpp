// libFuzzer: a frame image through the checks hv makes of capture images before and
// while ingesting (check_capture_files: header, size, channels, bit depth per depth
// encoding; load_camera_frame: pixels, NaN, negative depth). The first byte picks the
// file's extension (PNG, EXR, TIFF, PGM) and the depth encoding; the rest is the file.
// Seeds: tests/fuzz/corpus/image (tiny PNG8, PNG16 and EXR frames).
#include <string>

#include "ingest/capture.h"
#include "ingest/frame_images.h"
#include "tests/fuzz/libfuzzer/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  static const char* kExt[] = {"png", "exr", "tif", "pgm"};
  const std::string ext = kExt[data[0] % 4];
  const std::string file = hv::fuzz::write_input("frame." + ext, data + 1, size - 1);
  hv::Capture capture;
  capture.dir = hv::fuzz::scratch();
  hv::CaptureCamera cam;
  cam.camera.name = "cam0";
  cam.camera.width = 8;
  cam.camera.height = 6;
  cam.camera.K << 8, 0, 4, 0, 8, 3, 0, 0, 1;
  cam.colour = "frame." + ext;
  cam.depth = "frame." + ext;
  using Kind = hv::DepthEncoding::Kind;
  static const Kind kKinds[] = {Kind::kPng16, Kind::kExrMetres, Kind::kMsrInverse8};
  cam.encoding.kind = kKinds[(data[0] / 4) % 3];
  cam.encoding.min_z = 1;
  cam.encoding.max_z = 5;
  capture.cameras = {cam};
  if (!hv::check_capture_files(capture, 0, 0).is_ok()) return 0;
  hv::FrameImages images;
  (void)hv::load_camera_frame(capture, 0, 0, &images);
  return 0;
}
