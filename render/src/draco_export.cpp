#include <draco/compression/encode.h>
#include <draco/point_cloud/point_cloud_builder.h>

#include <cstdio>

#include "render/output_file.h"
#include "render/point_export.h"

namespace hv {
namespace {
Status write_encoded(const draco::PointCloud& pc, const std::string& path, int position_bits,
                     Env* env);
}  // namespace

Status write_draco(const std::vector<SliceSample>& samples, const std::string& path,
                   int position_bits, Env* env) {
  draco::PointCloudBuilder b;
  b.Start(static_cast<draco::PointIndex::ValueType>(samples.size()));
  // An empty cloud (an empty frame of a slice or selection) is written with no
  // attributes: Draco's quantisation reads a first value that is not there, and its
  // decoder rejects attributes of zero points. The file decodes to 0 points.
  if (samples.empty()) {
    draco::PointCloud empty;
    return write_encoded(empty, path, position_bits, env);
  }
  const int pos = b.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32);
  const int nrm = b.AddAttribute(draco::GeometryAttribute::NORMAL, 3, draco::DT_FLOAT32);
  const int col = b.AddAttribute(draco::GeometryAttribute::COLOR, 3, draco::DT_UINT8);
  for (size_t i = 0; i < samples.size(); ++i) {
    const draco::PointIndex p(static_cast<uint32_t>(i));
    b.SetAttributeValueForPoint(pos, p, samples[i].position);
    b.SetAttributeValueForPoint(nrm, p, samples[i].normal);
    b.SetAttributeValueForPoint(col, p, samples[i].colour);
  }
  std::unique_ptr<draco::PointCloud> pc = b.Finalize(false);
  return write_encoded(*pc, path, position_bits, env);
}

namespace {

Status write_encoded(const draco::PointCloud& pc, const std::string& path, int position_bits,
                     Env* env) {
  draco::Encoder enc;
  if (pc.num_points() > 0) {
    enc.SetAttributeQuantization(draco::GeometryAttribute::POSITION, position_bits);
    enc.SetAttributeQuantization(draco::GeometryAttribute::NORMAL, 10);
  }
  enc.SetEncodingMethod(draco::POINT_CLOUD_SEQUENTIAL_ENCODING);  // keeps sample order
  draco::EncoderBuffer buf;
  const draco::Status st = enc.EncodePointCloudToBuffer(pc, &buf);
  if (!st.ok()) return Status::io_error(path + ": Draco encode failed: " + st.error_msg_string());
  return publish_bytes(path, std::string_view(buf.data(), buf.size()), env);
}

}  // namespace
}  // namespace hv
