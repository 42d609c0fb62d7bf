#pragma once
// The VDB plugin's interface (render/vdb/vdb_points_plugin.cpp, built as hv_vdb.so and
// loaded by write_vdb_points on first use, store/base/plugin.h): OpenVDB alone has ~69,000
// symbol relocations, most of what every hv process spent starting before it moved here.
#include <cstddef>
#include <cstdint>
#include <string>

namespace hv {

// One column per attribute, `count` points each (xyz interleaved for the vectors).
struct VdbPointColumns {
  size_t count = 0;
  const float* positions = nullptr;
  const float* colours = nullptr;   // linear light ("Cd")
  const float* normals = nullptr;   // "N"
  const float* times = nullptr;     // "time", seconds
  const int32_t* labels = nullptr;  // "label"
};

// The plugin's entry point: the points as one OpenVDB PointDataGrid "points", encoded
// into *bytes; false with a one-line *error.
using VdbEncodePointsFn = bool (*)(const VdbPointColumns& points, std::string* bytes,
                                   std::string* error);
constexpr const char* kVdbPluginFile = "hv_vdb.so";
constexpr const char* kVdbEncodePointsEntry = "hv_vdb_encode_points_v1";

}  // namespace hv
