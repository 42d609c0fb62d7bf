#include <cstdio>
#include <cstring>

#include "render/output_file.h"
#include "render/point_export.h"

namespace hv {

Status write_ply(const std::vector<SliceSample>& samples, const std::string& path, Env* env) {
  std::string out =
      "ply\nformat binary_little_endian 1.0\ncomment written by hv (hyperslice export)\nelement "
      "vertex " +
      std::to_string(samples.size()) +
      "\nproperty float x\nproperty float y\nproperty float z\n"
      "property float nx\nproperty float ny\nproperty float nz\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\n"
      "property uint label\nproperty float time\nend_header\n";
  constexpr size_t kRecord = 6 * 4 + 3 + 4 + 4;
  size_t at = out.size();
  out.resize(at + kRecord * samples.size());
  for (const SliceSample& s : samples) {
    char* p = &out[at];
    std::memcpy(p, s.position, 12);
    std::memcpy(p + 12, s.normal, 12);
    std::memcpy(p + 24, s.colour, 3);
    std::memcpy(p + 27, &s.label, 4);
    std::memcpy(p + 31, &s.time, 4);
    at += kRecord;
  }
  return publish_bytes(path, out, env);
}

}  // namespace hv
