// store/base/ordered_pipeline.h: items finish in order at any thread count, the first
// error stops the source, and exceptions become Status values (bad_alloc: out of memory).
#include "store/base/ordered_pipeline.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <new>
#include <stdexcept>
#include <thread>
#include <vector>

#include "store/base/hash.h"

namespace hv {
namespace {

OrderedPipeline<size_t> pipeline(int threads, std::vector<size_t>* finished,
                                 std::atomic<size_t>* made) {
  OrderedPipeline<size_t> p;
  p.tokens = 8;
  p.threads = threads;
  p.make = [made](size_t i) {
    ++*made;
    return i;
  };
  p.work = [](size_t& i) {
    std::this_thread::sleep_for(std::chrono::microseconds((i * 7919) % 300));  // out of order
    return Status::ok();
  };
  p.finish = [finished](size_t& i) {
    finished->push_back(i);
    return Status::ok();
  };
  p.label = [](const size_t& i) { return "item " + std::to_string(i); };
  return p;
}

TEST(OrderedPipeline, FinishesInOrderAtAnyThreadCount) {
  for (int threads : {1, 2, 4}) {
    std::vector<size_t> finished;
    std::atomic<size_t> made{0};
    ASSERT_TRUE(run_ordered(200, pipeline(threads, &finished, &made)).is_ok());
    ASSERT_EQ(finished.size(), 200u);
    for (size_t i = 0; i < finished.size(); ++i) ASSERT_EQ(finished[i], i) << threads << " threads";
  }
}

TEST(OrderedPipeline, TheFirstErrorStopsTheSourceAndIsReturned) {
  std::vector<size_t> finished;
  std::atomic<size_t> made{0};
  auto p = pipeline(2, &finished, &made);
  p.work = [](size_t& i) { return i == 50 ? Status::corruption("bad tile") : Status::ok(); };
  const Status s = run_ordered(100000, p);
  EXPECT_TRUE(s.is_corruption()) << s.to_string();
  ASSERT_EQ(finished.size(), 50u);  // every item before the failed one, none after
  EXPECT_EQ(finished.back(), 49u);
  EXPECT_LT(made.load(), 50u + 8u + 1u);  // at most the tokens in flight beyond it were made

  finished.clear();
  p = pipeline(2, &finished, &made);
  p.finish = [&](size_t& i) {
    return i == 10 ? Status::io_error("disk full") : (finished.push_back(i), Status::ok());
  };
  EXPECT_TRUE(run_ordered(1000, p).is_io_error());
  EXPECT_EQ(finished.size(), 10u);
}

TEST(OrderedPipeline, ExceptionsBecomeStatusesNamingTheItem) {
  std::vector<size_t> finished;
  std::atomic<size_t> made{0};
  auto p = pipeline(2, &finished, &made);
  p.work = [](size_t& i) -> Status {
    if (i == 7) throw std::bad_alloc();
    return Status::ok();
  };
  Status s = run_ordered(100, p);
  ASSERT_TRUE(s.is_out_of_memory()) << s.to_string();
  EXPECT_NE(s.message().find("item 7"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("out of memory"), std::string::npos) << s.message();
  EXPECT_EQ(finished.size(), 7u);

  finished.clear();
  p.work = [](size_t& i) -> Status {
    if (i == 3) throw std::runtime_error("zstd said no");
    return Status::ok();
  };
  s = run_ordered(100, p);
  ASSERT_TRUE(s.is_io_error()) << s.to_string();
  EXPECT_EQ(s.message(), "item 3: zstd said no");
}

// The one FNV-1a, with hv's offset basis (hash.h): values that stores and journals hold
// must not change (computed independently: Python, the same prime and basis).
TEST(Fnv1a, ValuesOnDiskStayTheSame) {
  EXPECT_EQ(Fnv1a().value(), 1469598103934665603ull);
  EXPECT_EQ(Fnv1a().text("a").value(), 0x44bd8ad473cd9906ull);
  EXPECT_EQ(fnv1a_hex("foobar"), "88fad7c0a8ff07f2");
  const unsigned char le[8] = {1, 2, 3, 4, 5, 6, 7, 8};
  EXPECT_EQ(Fnv1a().u64(0x0807060504030201ull).value(), Fnv1a().bytes(le, 8).value());
}

}  // namespace
}  // namespace hv
