#include <cstdio>
#include <cstring>
#include <fstream>

#include "render/output_file.h"
#include "render/point_export.h"

namespace hv {

Status write_ply(const std::vector<SliceSample>& samples, const std::string& path, Env* env) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) return Status::io_error(path + ": cannot write PLY");
    f << "ply\nformat binary_little_endian 1.0\ncomment written by hv (hyperslice export)\n"
      << "element vertex " << samples.size() << "\n"
      << "property float x\nproperty float y\nproperty float z\n"
      << "property float nx\nproperty float ny\nproperty float nz\n"
      << "property uchar red\nproperty uchar green\nproperty uchar blue\n"
      << "property uint label\nproperty float time\nend_header\n";
    std::vector<char> rec(6 * 4 + 3 + 4 + 4);
    for (const SliceSample& s : samples) {
      char* p = rec.data();
      std::memcpy(p, s.position, 12);
      std::memcpy(p + 12, s.normal, 12);
      std::memcpy(p + 24, s.colour, 3);
      std::memcpy(p + 27, &s.label, 4);
      std::memcpy(p + 31, &s.time, 4);
      f.write(rec.data(), static_cast<std::streamsize>(rec.size()));
    }
    if (!f) return Status::io_error(path + ": write failed");
  }
  return publish_output(tmp, path, env);
}

}  // namespace hv
