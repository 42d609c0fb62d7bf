// The huge-page re-exec's decisions (jobs/system/huge_pages.h); every CLI test that runs a
// frame command goes through the re-exec itself.
#include "jobs/system/huge_pages.h"

#include <gtest/gtest.h>

namespace hv {
namespace {

TEST(HugePages, TheTunableIsAddedOnceAndAUsersOwnIsKept) {
  const std::string both = "glibc.malloc.hugetlb=1:glibc.malloc.mmap_threshold=1048576";
  EXPECT_EQ(huge_page_tunables(nullptr), both);
  EXPECT_EQ(huge_page_tunables(""), both);
  EXPECT_EQ(huge_page_tunables("glibc.malloc.arena_max=2"), "glibc.malloc.arena_max=2:" + both);
  EXPECT_EQ(huge_page_tunables("glibc.malloc.mmap_threshold=65536"),
            "glibc.malloc.mmap_threshold=65536:glibc.malloc.hugetlb=1")
      << "the user's threshold stands";
  EXPECT_EQ(huge_page_tunables("glibc.malloc.hugetlb=1"), "") << "already set: no second exec";
  EXPECT_EQ(huge_page_tunables("glibc.malloc.hugetlb=0"), "") << "the user's choice stands";
}

TEST(HugePages, OnlyCommandsThatWorkOnFramesReexecute) {
  auto wants = [](std::vector<const char*> a) {
    return wants_huge_pages(static_cast<int>(a.size()), a.data());
  };
  EXPECT_TRUE(wants({"hv", "run", "job.toml"}));
  EXPECT_TRUE(wants({"hv", "ingest", "capture.toml", "store"}));
  EXPECT_TRUE(wants({"hv", "--log-level", "info", "run", "job.toml"}));
  EXPECT_TRUE(wants({"hv", "--log-level=debug", "demo"}));
  EXPECT_FALSE(wants({"hv", "--version"}));
  EXPECT_FALSE(wants({"hv", "info", "store"}));
  EXPECT_FALSE(wants({"hv", "ops"}));
  EXPECT_FALSE(wants({"hv", "check", "run"})) << "a store named run is not the command";
  EXPECT_FALSE(wants({"hv"}));
}

}  // namespace
}  // namespace hv
