// libFuzzer: a capture manifest through load_capture (cameras, calibration, frame
// patterns, depth encodings). Seeds: tests/fuzz/corpus/capture.
#include "ingest/capture.h"
#include "tests/fuzz/libfuzzer/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  hv::Capture capture;
  (void)hv::load_capture(hv::fuzz::write_input("capture.toml", data, size), &capture);
  return 0;
}
