#pragma once
// check_store: fsck for a store (hv check). Replays the manifest, verifies every block
// the store names (of every readable version, so that undo works, and of the pending
// transaction) against its checksum and the manifest, checks
// every segment header, and lists the files no version names. Reads only: nothing in
// the store is written or removed.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "store/base/status.h"
#include "store/env.h"

namespace hv {

struct CheckReport {
  std::vector<std::string> problems;  // damage, each naming the file and offset
  std::vector<std::string> notes;     // not damage: a torn tail, unreferenced or kept files
  uint64_t versions_checked = 0;
  uint64_t segments_checked = 0;
  uint64_t blocks_checked = 0;
  uint64_t samples_checked = 0;
  uint64_t bytes_checked = 0;
  bool ok() const { return problems.empty(); }
  std::string to_json() const;
};

// Fills *report. The returned Status is not ok only when checking itself failed (an I/O
// error reading the folder); damage is reported in report->problems.
Status check_store(Env* env, const std::string& path, CheckReport* report,
                   const std::function<void(uint64_t done, uint64_t total)>& progress = nullptr);

}  // namespace hv
