#pragma once
// What a job writes outside its store, checked before anything runs (docs/reliability.md,
// "No output lands in a store"): no output, journal or summary may lie inside a store
// folder the job reads or writes (its files, or any name the store may create later), and
// no two of them may be one file.
#include <map>
#include <string>
#include <vector>

#include "store/base/status.h"

namespace hv {

// A file something of the job writes, and who: "job.toml:12:1: step 3 (render.splat)
// option 'output'" or "--journal".
struct OutputClaim {
  std::string path;
  std::string who;
};

class OutputPaths {
 public:
  // `stores`: the store folders (the job's, a paste's source, ...).
  explicit OutputPaths(const std::vector<std::string>& stores);

  // InvalidArgument "WHO: PATH lies inside the store STORE ..." or "WHO: PATH is also
  // written by OTHER" (the first claim of that file).
  Status claim(const OutputClaim& c);

 private:
  std::string resolved(const std::string& path);

  std::vector<std::pair<std::string, std::string>> stores_;  // resolved, as given
  std::map<std::string, std::string> parents_;               // parent folder as given -> resolved
  std::map<std::string, std::string> claims_;                // resolved path -> who
};

}  // namespace hv
