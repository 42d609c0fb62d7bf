// libFuzzer: a job file through parse_job (TOML guard, toml++, ${vars}, every operator's
// option checks). Seeds: tests/fuzz/corpus/job.
#include "jobs/job.h"
#include "tests/fuzz/libfuzzer/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  hv::Job job;
  (void)hv::parse_job(hv::fuzz::write_input("job.toml", data, size), {{"out", "o"}}, &job);
  return 0;
}
