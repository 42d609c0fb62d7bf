// Memory is a contract: an ingest whose store is more than 10x --mem stays under
// --mem plus the fixed overhead of the process (libraries, TBB), measured here as the
// peak RSS of a one-frame ingest by the same binary.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "ingest/synth/synth.h"
#include "tests/support/test_support.h"

namespace hv {
namespace {

uint64_t peak_of(const std::string& summary) {
  return nlohmann::json::parse(test::read_text(summary)).at("peak_rss_bytes").get<uint64_t>();
}

TEST(Memory, IngestOfAStoreTenTimesTheBudgetStaysUnderIt) {
  test::ScratchDir d("memory");
  SynthOptions o;
  o.cameras = 2;
  o.width = 320;
  o.height = 240;
  o.frames = 100;
  Capture cap;
  ASSERT_TRUE(synthesise(o, d / "cap", &cap).is_ok());
  SynthOptions tiny = o;
  tiny.frames = 1;
  tiny.width = 64;
  tiny.height = 48;
  Capture tcap;
  ASSERT_TRUE(synthesise(tiny, d / "tiny", &tcap).is_ok());

  test::RunResult r = test::run_hv("ingest -q --summary " + d / "tiny.json" + " " + tcap.path + " " + d / "t");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const uint64_t overhead = peak_of(d / "tiny.json");

  const uint64_t mem = 48ull << 20;
  r = test::run_hv("ingest -q --mem 48M --summary " + d / "big.json" + " " + cap.path + " " + d / "s");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(test::read_text(d / "big.json"));
  const uint64_t peak = j.at("peak_rss_bytes").get<uint64_t>();
  const uint64_t on_disk = j.at("store").at("bytes_on_disk").get<uint64_t>();
  const uint64_t raw = j.at("surfels_written").get<uint64_t>() * sizeof(Hypersurfel);
  std::printf("[ figures  ] --mem %llu MiB: peak RSS %.1f MiB = fixed %.1f MiB + %.1f MiB; store %.1f MiB on disk "
              "(%.1f MiB decoded), %d frame(s) in flight\n",
              static_cast<unsigned long long>(mem >> 20), peak / 1048576.0, overhead / 1048576.0,
              (peak - std::min(peak, overhead)) / 1048576.0, on_disk / 1048576.0, raw / 1048576.0,
              j.at("frames_in_flight").get<int>());
  EXPECT_GE(on_disk, 10 * mem) << "the data must be many times the budget";
  EXPECT_LE(peak, overhead + mem);
}

}  // namespace
}  // namespace hv
