#pragma once
// Transparent huge pages for hv's large allocations (slices, projected splats, graph
// cuts, decoded tiles). glibc (2.35 and later) backs malloc's large chunks with them when
// the tunable glibc.malloc.hugetlb=1 is set, and reads tunables only at process start, so
// a command that works on frames re-executes itself once with it set. Where the kernel's
// THP mode is "madvise", large buffers are then faulted in 2 MiB at a time rather than
// 4 KiB: docs/PERFORMANCE.md, "Huge pages", has the measured effect. The same exec fixes
// malloc's mmap threshold at 1 MiB (glibc.malloc.mmap_threshold; glibc otherwise raises it
// to the largest buffer freed, after which a frame's buffers stay in each thread's arena):
// large buffers go back to the system when freed, which keeps a frame command's peak
// under --mem (the ingest memory test: 42-47 MiB above the fixed part before, 29-32
// after). HV_HUGE_PAGES=0, or a GLIBC_TUNABLES that already names glibc.malloc.hugetlb,
// leaves the process as it is; one naming mmap_threshold keeps its own.

#include <string>

namespace hv {

// The GLIBC_TUNABLES value to re-execute with, given the current one (nullptr: unset),
// or "" where none is needed (the tunable is set either way already).
std::string huge_page_tunables(const char* current);

// Whether the command line runs a command that works on frames (ingest, run, demo,
// synth, capture, compact, submit), as against one that only reads a little of a store
// or prints (info, check, log, ops, --version, --help), which should start fast.
bool wants_huge_pages(int argc, const char* const* argv);

// Re-executes /proc/self/exe with argv and the tunable set, where supported and not yet
// done; returns only where it did not (any failure included). hv calls it for the
// commands wants_huge_pages() names, hv_bench always.
void reexec_with_huge_pages(char** argv);

}  // namespace hv
