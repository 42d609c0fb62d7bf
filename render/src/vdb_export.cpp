// The one translation unit that includes OpenVDB (its headers cost ~40 s to compile).
#include <openvdb/io/Stream.h>
#include <openvdb/openvdb.h>
#include <openvdb/points/PointConversion.h>
#include <openvdb/points/PointCount.h>

#include <cstdio>
#include <sstream>

#include "render/output_file.h"
#include "render/point_export.h"
#include "store/colour.h"

namespace hv {

Status write_vdb_points(const std::vector<SliceSample>& samples, const std::string& path, Env* env) {
  openvdb::initialize();
  using namespace openvdb;
  std::vector<Vec3R> positions(samples.size());
  std::vector<Vec3f> colours(samples.size()), normals(samples.size());
  std::vector<float> times(samples.size());
  std::vector<int32_t> labels(samples.size());
  for (size_t i = 0; i < samples.size(); ++i) {
    const SliceSample& s = samples[i];
    positions[i] = Vec3R(s.position[0], s.position[1], s.position[2]);
    // Cd in linear light: Houdini (and OpenVDB's own conventions) read it so; the samples are sRGB.
    colours[i] = Vec3f(srgb_to_linear(s.colour[0]), srgb_to_linear(s.colour[1]), srgb_to_linear(s.colour[2]));
    normals[i] = Vec3f(s.normal[0], s.normal[1], s.normal[2]);
    times[i] = s.time;
    labels[i] = static_cast<int32_t>(s.label);
  }
  try {
    points::PointAttributeVector<Vec3R> pw(positions);
    const float voxel = samples.empty() ? 0.1f : points::computeVoxelSize(pw, 8);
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
    add("Cd", colours);   // Houdini's colour attribute
    add("N", normals);
    add("time", times);
    add("label", labels);
    grid->setName("points");
    std::ostringstream bytes(std::ios::binary);
    io::Stream(bytes).write({grid});
    HV_RETURN_IF_ERROR(publish_bytes(path, bytes.str(), env));
  } catch (const std::exception& e) {
    return Status::io_error(path + ": OpenVDB write failed: " + e.what());
  }
  return Status::ok();
}

}  // namespace hv
