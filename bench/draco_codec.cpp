#include "bench/draco_codec.h"

#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/point_cloud/point_cloud_builder.h>

#include <chrono>
#include <cmath>

namespace hv::bench {
namespace {

std::unique_ptr<draco::PointCloud> build(const std::vector<Hypersurfel>& s, bool normals) {
  draco::PointCloudBuilder b;
  b.Start(static_cast<draco::PointIndex::ValueType>(s.size()));
  const int pos = b.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32);
  const int nrm =
      normals ? b.AddAttribute(draco::GeometryAttribute::NORMAL, 3, draco::DT_FLOAT32) : -1;
  const int col = b.AddAttribute(draco::GeometryAttribute::COLOR, 3, draco::DT_UINT8);
  for (size_t i = 0; i < s.size(); ++i) {
    const draco::PointIndex p(static_cast<uint32_t>(i));
    b.SetAttributeValueForPoint(pos, p, s[i].position);
    if (normals) b.SetAttributeValueForPoint(nrm, p, s[i].normal);
    b.SetAttributeValueForPoint(col, p, s[i].colour);
  }
  return b.Finalize(false);
}

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

DracoResult draco_encode(const std::vector<Hypersurfel>& s, int position_bits, int normal_bits) {
  DracoResult r;
  if (s.empty()) return r;
  auto pc = build(s, normal_bits > 0);
  draco::Encoder enc;
  enc.SetAttributeQuantization(draco::GeometryAttribute::POSITION, position_bits);
  if (normal_bits > 0) enc.SetAttributeQuantization(draco::GeometryAttribute::NORMAL, normal_bits);
  enc.SetSpeedOptions(5, 5);
  enc.SetEncodingMethod(draco::POINT_CLOUD_KD_TREE_ENCODING);
  draco::EncoderBuffer buf;
  auto t0 = std::chrono::steady_clock::now();
  if (!enc.EncodePointCloudToBuffer(*pc, &buf).ok()) return r;
  r.encode_seconds = seconds_since(t0);
  r.bytes = buf.size();
  t0 = std::chrono::steady_clock::now();
  {
    draco::DecoderBuffer db;
    db.Init(buf.data(), buf.size());
    draco::Decoder dec;
    auto out = dec.DecodePointCloudFromBuffer(&db);
    r.decode_seconds = seconds_since(t0);
  }
  // Error, with the sequential method (same quantisation, keeps the point order).
  enc.SetEncodingMethod(draco::POINT_CLOUD_SEQUENTIAL_ENCODING);
  draco::EncoderBuffer seq;
  if (!enc.EncodePointCloudToBuffer(*pc, &seq).ok()) return r;
  draco::DecoderBuffer db;
  db.Init(seq.data(), seq.size());
  draco::Decoder dec;
  auto out = dec.DecodePointCloudFromBuffer(&db);
  if (!out.ok()) return r;
  const draco::PointAttribute* pa =
      out.value()->GetNamedAttribute(draco::GeometryAttribute::POSITION);
  for (size_t i = 0; i < s.size(); ++i) {
    float p[3];
    pa->GetMappedValue(draco::PointIndex(static_cast<uint32_t>(i)), p);
    for (int a = 0; a < 3; ++a)
      r.max_pos_error = std::max(r.max_pos_error, std::abs(double(p[a]) - s[i].position[a]));
  }
  return r;
}

}  // namespace hv::bench
