// The VDB plugin (render/src/vdb_plugin.h): the one translation unit that includes
// OpenVDB (its headers cost ~40 s to compile), built as hv_vdb.so.
#include <openvdb/io/Stream.h>
#include <openvdb/openvdb.h>
#include <openvdb/points/PointConversion.h>
#include <openvdb/points/PointCount.h>

#include <sstream>
#include <vector>

#include "render/src/vdb_plugin.h"

extern "C" __attribute__((visibility("default"))) bool hv_vdb_encode_points_v1(
    const hv::VdbPointColumns& in, std::string* bytes, std::string* error) {
  openvdb::initialize();
  using namespace openvdb;
  const size_t n = in.count;
  std::vector<Vec3R> positions(n);
  std::vector<Vec3f> colours(n), normals(n);
  std::vector<float> times(in.times, in.times + n);
  std::vector<int32_t> labels(in.labels, in.labels + n);
  for (size_t i = 0; i < n; ++i) {
    positions[i] = Vec3R(in.positions[3 * i], in.positions[3 * i + 1], in.positions[3 * i + 2]);
    colours[i] = Vec3f(in.colours[3 * i], in.colours[3 * i + 1], in.colours[3 * i + 2]);
    normals[i] = Vec3f(in.normals[3 * i], in.normals[3 * i + 1], in.normals[3 * i + 2]);
  }
  try {
    points::PointAttributeVector<Vec3R> pw(positions);
    const float voxel = n == 0 ? 0.1f : points::computeVoxelSize(pw, 8);
    math::Transform::Ptr xf = math::Transform::createLinearTransform(voxel);
    tools::PointIndexGrid::Ptr index = tools::createPointIndexGrid<tools::PointIndexGrid>(pw, *xf);
    points::PointDataGrid::Ptr grid =
        points::createPointDataGrid<points::NullCodec, points::PointDataGrid>(*index, pw, *xf);
    using IndexTree = tools::PointIndexGrid::TreeType;
    auto add = [&](const char* name, auto& values) {
      using T = typename std::decay_t<decltype(values)>::value_type;
      points::appendAttribute<T>(grid->tree(), name);
      points::PointAttributeVector<T> w(values);
      points::populateAttribute<points::PointDataTree, IndexTree, points::PointAttributeVector<T>>(
          grid->tree(), index->tree(), name, w);
    };
    add("Cd", colours);  // Houdini's colour attribute
    add("N", normals);
    add("time", times);
    add("label", labels);
    grid->setName("points");
    std::ostringstream out(std::ios::binary);
    io::Stream(out).write({grid});
    *bytes = out.str();
  } catch (const std::exception& e) {
    *error = e.what();
    return false;
  }
  return true;
}
