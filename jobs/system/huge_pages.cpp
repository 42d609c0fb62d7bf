#include "jobs/system/huge_pages.h"

#include <unistd.h>

#include <cstdlib>
#include <cstring>

namespace hv {

std::string huge_page_tunables(const char* current) {
  const std::string now = current ? current : "";
  if (now.find("glibc.malloc.hugetlb") != std::string::npos)
    return "";  // done, or the user's choice
  std::string t = now.empty() ? "glibc.malloc.hugetlb=1" : now + ":glibc.malloc.hugetlb=1";
  if (now.find("glibc.malloc.mmap_threshold") == std::string::npos)
    t += ":glibc.malloc.mmap_threshold=1048576";
  return t;
}

bool wants_huge_pages(int argc, const char* const* argv) {
  static const char* const kCommands[] = {"ingest",  "run",     "demo",  "synth",
                                          "capture", "compact", "submit"};
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--log-level") == 0) {  // the one top-level option with a value
      ++i;
      continue;
    }
    if (argv[i][0] == '-') continue;
    for (const char* c : kCommands) {
      if (std::strcmp(argv[i], c) == 0) return true;
    }
    return false;  // the first other word is the command
  }
  return false;
}

void reexec_with_huge_pages(char** argv) {
#if defined(__GLIBC__) && (__GLIBC__ > 2 || (__GLIBC__ == 2 && __GLIBC_MINOR__ >= 35))
  const char* off = std::getenv("HV_HUGE_PAGES");
  if (off && std::strcmp(off, "0") == 0) return;
  const char* was = std::getenv("GLIBC_TUNABLES");
  const std::string before = was ? was : "";
  const std::string tunables = huge_page_tunables(was);
  if (tunables.empty()) return;
  if (::setenv("GLIBC_TUNABLES", tunables.c_str(), 1) != 0) return;
  ::execv("/proc/self/exe", argv);
  // exec failed: go on as we are
  if (was)
    ::setenv("GLIBC_TUNABLES", before.c_str(), 1);
  else
    ::unsetenv("GLIBC_TUNABLES");
#else
  (void)argv;
#endif
}

}  // namespace hv
