// OpenVDB points through the VDB plugin (render/src/vdb_plugin.h), loaded on first use.
#include <mutex>
#include <vector>

#include "render/output_file.h"
#include "render/point_export.h"
#include "render/src/vdb_plugin.h"
#include "store/base/plugin.h"
#include "store/model/colour.h"

namespace hv {
namespace {

Status vdb_plugin(VdbEncodePointsFn* out) {
  static std::once_flag once;
  static VdbEncodePointsFn fn = nullptr;
  static Status status;
  std::call_once(once, [] {
    void* entry = nullptr;
    status = load_plugin_entry(kVdbPluginFile, kVdbEncodePointsEntry, &entry);
    fn = reinterpret_cast<VdbEncodePointsFn>(entry);
  });
  *out = fn;
  return status;
}

}  // namespace

Status write_vdb_points(const std::vector<SliceSample>& samples, const std::string& path,
                        Env* env) {
  VdbEncodePointsFn encode = nullptr;
  HV_RETURN_IF_ERROR(vdb_plugin(&encode).with_context(path));
  const size_t n = samples.size();
  std::vector<float> positions(3 * n), colours(3 * n), normals(3 * n), times(n);
  std::vector<int32_t> labels(n);
  for (size_t i = 0; i < n; ++i) {
    const SliceSample& s = samples[i];
    for (int c = 0; c < 3; ++c) {
      positions[3 * i + c] = s.position[c];
      // Cd in linear light: Houdini (and OpenVDB's own conventions) read it so; the samples are
      // sRGB.
      colours[3 * i + c] = srgb_to_linear(s.colour[c]);
      normals[3 * i + c] = s.normal[c];
    }
    times[i] = s.time;
    labels[i] = static_cast<int32_t>(s.label);
  }
  VdbPointColumns columns;
  columns.count = n;
  columns.positions = positions.data();
  columns.colours = colours.data();
  columns.normals = normals.data();
  columns.times = times.data();
  columns.labels = labels.data();
  std::string bytes, error;
  if (!encode(columns, &bytes, &error))
    return Status::io_error(path + ": OpenVDB write failed: " + error);
  return publish_bytes(path, bytes, env);
}

}  // namespace hv
