// Point exports read back with each format's own library: PLY (parsed per its header),
// Draco (draco::Decoder), OpenVDB points (openvdb::io::File).
#include <OpenImageIO/imageio.h>
#include <draco/compression/decode.h>
#include <gtest/gtest.h>
#include <openvdb/openvdb.h>
#include <openvdb/points/PointCount.h>
#include <openvdb/points/PointDataGrid.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include "render/image.h"
#include "render/render.h"
#include "tests/support/test_support.h"

namespace hv {
namespace {

std::vector<SliceSample> samples(size_t n) {
  std::vector<SliceSample> s(n);
  for (size_t i = 0; i < n; ++i) {
    s[i] = SliceSample{};
    s[i].position[0] = 0.01f * (i % 37);
    s[i].position[1] = 0.02f * (i % 11);
    s[i].position[2] = 1.0f + 0.001f * i;
    s[i].normal[2] = 1.0f;
    s[i].colour[0] = static_cast<uint8_t>(i);
    s[i].colour[1] = 100;
    s[i].colour[2] = 200;
    s[i].label = static_cast<uint32_t>(i % 5);
    s[i].time = 0.5f;
  }
  return s;
}

TEST(Export, FrameRatesAreWrittenAsExactFractions) {
  const auto rate = [](double fps) {
    int64_t n = 0, d = 0;
    frame_rate_rational(fps, &n, &d);
    return std::to_string(n) + "/" + std::to_string(d);
  };
  EXPECT_EQ(rate(24000.0 / 1001), "24000/1001");
  EXPECT_EQ(rate(23.976), "24000/1001");
  EXPECT_EQ(rate(29.97), "30000/1001");
  EXPECT_EQ(rate(59.94), "60000/1001");
  EXPECT_EQ(rate(25), "25/1");
  EXPECT_EQ(rate(12.5), "25/2");
  EXPECT_EQ(rate(15), "15/1");
}

// An EXR says where its camera was (OpenEXR's worldToCamera and worldToNDC), its frame
// rate, and writes Z = +inf where nothing was drawn.
TEST(Export, ExrFramesCarryTheirCameraFrameRateAndAFarZWhereEmpty) {
  test::ScratchDir d("exr-camera");
  Camera cam;
  cam.width = 40;
  cam.height = 30;
  cam.K << 50, 0, 19.5, 0, 50, 14.5, 0, 0, 1;
  cam.R = Eigen::AngleAxisd(0.3, Eigen::Vector3d(0, 1, 0)).toRotationMatrix();
  cam.t = Eigen::Vector3d(0.1, -0.2, 0.5);
  Image img;
  img.resize(40, 30);
  img.z.assign(40 * 30, 0.0f);
  img.z[5] = 2.0f;
  img.rgba[4 * 5 + 3] = 1.0f;
  ExrMetadata meta;
  meta.camera = &cam;
  meta.fps = 24000.0 / 1001;
  ASSERT_TRUE(write_exr(img, d / "f.exr", nullptr, 1, ExrCompression::kZip, meta).is_ok());
  auto in = OIIO::ImageInput::open(d / "f.exr");
  ASSERT_TRUE(in);
  const OIIO::ImageSpec& spec = in->spec();
  const OIIO::ParamValue* w2c = spec.find_attribute("worldToCamera");
  const OIIO::ParamValue* w2n = spec.find_attribute("worldToNDC");
  const OIIO::ParamValue* fps = spec.find_attribute("FramesPerSecond");
  ASSERT_TRUE(w2c && w2n && fps) << "worldToCamera, worldToNDC and the frame rate";
  const float* m = static_cast<const float*>(w2c->data());
  const float* n = static_cast<const float*>(w2n->data());
  const int* r = static_cast<const int*>(fps->data());
  EXPECT_EQ(r[0], 24000);
  EXPECT_EQ(r[1], 1001);
  // A world point: in OpenEXR's camera space (y up) and at the pixel hv projects it to.
  const Eigen::Vector3d X(0.3, 0.2, 2.5);
  const Eigen::Vector3d c = cam.R * X + cam.t;
  double u = 0, v = 0, depth = 0;
  ASSERT_TRUE(cam.project(X, &u, &v, &depth));
  const double row[4] = {X.x(), X.y(), X.z(), 1};
  double pc[4] = {0, 0, 0, 0}, pn[4] = {0, 0, 0, 0};
  for (int j = 0; j < 4; ++j) {
    for (int i = 0; i < 4; ++i) {
      pc[j] += row[i] * m[4 * i + j];
      pn[j] += row[i] * n[4 * i + j];
    }
  }
  EXPECT_NEAR(pc[0], c.x(), 1e-5);
  EXPECT_NEAR(pc[1], -c.y(), 1e-5) << "y up";
  EXPECT_NEAR(pc[2], c.z(), 1e-5) << "z into the view";
  EXPECT_NEAR(pn[0] / pn[3], (u + 0.5) / 40, 1e-5);
  EXPECT_NEAR(pn[1] / pn[3], (v + 0.5) / 30, 1e-5);
  std::vector<float> z(40 * 30);
  const int cz =
      static_cast<int>(std::find(spec.channelnames.begin(), spec.channelnames.end(), "Z") -
                       spec.channelnames.begin());
  ASSERT_TRUE(in->read_image(0, 0, cz, cz + 1, OIIO::TypeDesc::FLOAT, z.data()));
  EXPECT_EQ(z[5], 2.0f);
  EXPECT_TRUE(std::isinf(z[0]) && z[0] > 0) << "nothing drawn: far";
}

// A rendered EXR frame holds premultiplied scene-linear light and says its primaries:
// the chromaticities attribute of Rec.709 / sRGB with D65 white, as Nuke and OCIO-aware
// readers take it.
TEST(Export, ExrFramesSayTheirPrimariesAndKeepPremultipliedLinearLight) {
  test::ScratchDir d("exr-chroma");
  Image img;
  img.resize(2, 1);
  const float px[8] = {0.5f, 0.25f, 0.125f, 1.0f,
                       0.1f, 0.05f, 0.02f,  0.5f};  // the second half covered
  std::copy(px, px + 8, img.rgba.begin());
  img.z = {2.0f, 3.0f};
  ASSERT_TRUE(write_exr(img, d / "f.exr").is_ok());
  auto in = OIIO::ImageInput::open(d / "f.exr");
  ASSERT_TRUE(in);
  const OIIO::ParamValue* chroma = in->spec().find_attribute("chromaticities");
  ASSERT_TRUE(chroma) << "no chromaticities attribute";
  ASSERT_EQ(chroma->type(), OIIO::TypeDesc(OIIO::TypeDesc::FLOAT, 8));
  const float* c = static_cast<const float*>(chroma->data());
  const float rec709[8] = {0.64f, 0.33f, 0.30f, 0.60f, 0.15f, 0.06f, 0.3127f, 0.3290f};
  for (int i = 0; i < 8; ++i) EXPECT_NEAR(c[i], rec709[i], 1e-4) << i;
  std::vector<float> got(2 * in->spec().nchannels);
  ASSERT_TRUE(in->read_image(0, 0, 0, 4, OIIO::TypeDesc::FLOAT, got.data()));
  for (int i = 0; i < 8; ++i) EXPECT_EQ(got[i], px[i]) << "stored as rendered, premultiplied";
}

// Every lossless compression a render offers gives back the rendered floats exactly,
// says its name in the header, and writes the same bytes on one thread and on two.
TEST(Export, ExrCompressionsAreLosslessAndTheSameAtAnyThreadCount) {
  test::ScratchDir d("exr-compression");
  Image img;
  img.resize(97, 41);  // not a whole number of 16-scanline blocks
  for (size_t i = 0; i < img.rgba.size(); ++i) img.rgba[i] = std::sin(0.37f * i) * 0.5f + 0.5f;
  for (size_t i = 0; i < img.z.size(); ++i)
    img.z[i] = 1.0f + 0.01f * i, img.id[i] = static_cast<uint32_t>(i % 7);
  const std::pair<const char*, const char*> kinds[] = {
      {"zip", "zip"}, {"zips", "zips"}, {"piz", "piz"}, {"rle", "rle"}, {"none", "none"}};
  for (const auto& [name, oiio_name] : kinds) {
    ExrCompression c;
    ASSERT_TRUE(exr_compression_named(name, &c)) << name;
    const std::string one = d / (std::string(name) + "-1.exr"),
                      two = d / (std::string(name) + "-2.exr");
    ASSERT_TRUE(write_exr(img, one, nullptr, 1, c).is_ok()) << name;
    ASSERT_TRUE(write_exr(img, two, nullptr, 2, c).is_ok()) << name;
    EXPECT_EQ(test::read_text(one), test::read_text(two)) << name << ": one thread and two";
    auto in = OIIO::ImageInput::open(one);
    ASSERT_TRUE(in) << name;
    EXPECT_EQ(in->spec().get_string_attribute("compression"), oiio_name);
    ASSERT_EQ(in->spec().nchannels, 6);
    std::vector<float> got(static_cast<size_t>(97) * 41 * 6);
    ASSERT_TRUE(in->read_image(0, 0, 0, 6, OIIO::TypeDesc::FLOAT, got.data())) << name;
    for (size_t p = 0; p < img.z.size(); ++p) {
      for (int k = 0; k < 4; ++k)
        ASSERT_EQ(got[6 * p + k], img.rgba[4 * p + k]) << name << " pixel " << p;
      ASSERT_EQ(got[6 * p + 4], img.z[p]) << name << " pixel " << p;
      ASSERT_EQ(got[6 * p + 5], static_cast<float>(img.id[p])) << name << " pixel " << p;
    }
  }
  ExrCompression c;
  EXPECT_FALSE(exr_compression_named("dwaa", &c)) << "lossy kinds are not offered";
}

TEST(Export, PlyIsBinaryWithTheDeclaredVerticesAndProperties) {
  test::ScratchDir d("ply");
  const auto s = samples(123);
  ASSERT_TRUE(write_ply(s, d / "a.ply").is_ok());
  std::ifstream f(d / "a.ply", std::ios::binary);
  std::string line, header;
  size_t count = 0;
  while (std::getline(f, line) && line != "end_header") {
    header += line + "\n";
    if (line.rfind("element vertex ", 0) == 0) count = std::stoul(line.substr(15));
  }
  EXPECT_NE(header.find("format binary_little_endian 1.0"), std::string::npos);
  EXPECT_NE(header.find("property uchar red"), std::string::npos);
  EXPECT_NE(header.find("property float nx"), std::string::npos);
  ASSERT_EQ(count, 123u);
  std::vector<char> rec(35);
  for (size_t i = 0; i < count; ++i) {
    ASSERT_TRUE(f.read(rec.data(), 35)) << i;
    float p[3];
    std::memcpy(p, rec.data(), 12);
    ASSERT_EQ(p[2], s[i].position[2]);
    ASSERT_EQ(static_cast<uint8_t>(rec[24]), s[i].colour[0]);
  }
  EXPECT_FALSE(f.read(rec.data(), 1)) << "no trailing bytes";
}

// A .drc file decoded by Draco's own decoder.
draco::StatusOr<std::unique_ptr<draco::PointCloud>> decode_drc(const std::string& path) {
  const std::string bytes = test::read_text(path);
  draco::DecoderBuffer buf;
  buf.Init(bytes.data(), bytes.size());
  draco::Decoder dec;
  return dec.DecodePointCloudFromBuffer(&buf);
}

TEST(Export, DracoDecodesToTheSamePoints) {
  test::ScratchDir d("drc");
  const auto s = samples(500);
  ASSERT_TRUE(write_draco(s, d / "a.drc", 16).is_ok());
  auto pc = decode_drc(d / "a.drc");
  ASSERT_TRUE(pc.ok()) << pc.status().error_msg_string();
  ASSERT_EQ(pc.value()->num_points(), 500u);
  const draco::PointAttribute* pos =
      pc.value()->GetNamedAttribute(draco::GeometryAttribute::POSITION);
  const draco::PointAttribute* col = pc.value()->GetNamedAttribute(draco::GeometryAttribute::COLOR);
  ASSERT_TRUE(pos && col);
  for (uint32_t i = 0; i < 500; ++i) {
    float p[3];
    uint8_t c[3];
    pos->GetMappedValue(draco::PointIndex(i), p);
    col->GetMappedValue(draco::PointIndex(i), c);
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(p[a], s[i].position[a], 1e-4);  // 16-bit quantisation
    EXPECT_EQ(c[0], s[i].colour[0]);
  }
}

TEST(Export, OpenVdbPointsCarryPositionsColoursAndLabels) {
  test::ScratchDir d("vdb");
  const auto s = samples(777);
  ASSERT_TRUE(write_vdb_points(s, d / "a.vdb").is_ok());
  openvdb::initialize();
  openvdb::io::File file(d / "a.vdb");
  file.open();
  openvdb::GridBase::Ptr base = file.readGrid("points");
  file.close();
  auto grid = openvdb::gridPtrCast<openvdb::points::PointDataGrid>(base);
  ASSERT_TRUE(grid);
  EXPECT_EQ(openvdb::points::pointCount(grid->tree()), 777u);
  auto leaf = grid->tree().cbeginLeaf();
  ASSERT_TRUE(leaf);
  const auto& desc = leaf->attributeSet().descriptor();
  for (const char* a : {"P", "Cd", "N", "time", "label"})
    EXPECT_NE(desc.find(a), openvdb::points::AttributeSet::INVALID_POS) << a;
  // Every exported position is found again (world space = voxel + index offset), with its
  // colour as linear-light Cd (what Houdini reads), not the samples' sRGB bytes.
  double max_err = 0, max_cd_err = 0;
  size_t seen = 0;
  for (; leaf; ++leaf) {
    openvdb::points::AttributeHandle<openvdb::Vec3f> ph(leaf->constAttributeArray("P"));
    openvdb::points::AttributeHandle<openvdb::Vec3f> cd(leaf->constAttributeArray("Cd"));
    for (auto idx = leaf->beginIndexOn(); idx; ++idx) {
      const openvdb::Vec3d w =
          grid->transform().indexToWorld(ph.get(*idx) + idx.getCoord().asVec3d());
      double best = 1e9;
      const SliceSample* near = nullptr;
      for (const SliceSample& x : s) {
        const double e = (w - openvdb::Vec3d(x.position[0], x.position[1], x.position[2])).length();
        if (e < best) best = e, near = &x;
      }
      max_err = std::max(max_err, best);
      for (int c = 0; c < 3; ++c) {
        const double c8 = near->colour[c] / 255.0;
        const double lin = c8 <= 0.04045 ? c8 / 12.92 : std::pow((c8 + 0.055) / 1.055, 2.4);
        max_cd_err = std::max(max_cd_err, std::abs(cd.get(*idx)[c] - lin));
      }
      ++seen;
    }
  }
  EXPECT_EQ(seen, 777u);
  EXPECT_LT(max_err, 1e-5);
  EXPECT_LT(max_cd_err, 1e-4) << "Cd is linear light";
}

TEST(Export, AnEmptyFrameIsAValidEmptyFileInEveryFormat) {
  test::ScratchDir d("empty");
  const std::vector<SliceSample> none;
  ASSERT_TRUE(write_ply(none, d / "a.ply").is_ok());
  EXPECT_NE(test::read_text(d / "a.ply").find("element vertex 0\n"), std::string::npos);

  ASSERT_TRUE(write_draco(none, d / "a.drc", 16).is_ok());  // crashed in Draco's quantisation
  auto pc = decode_drc(d / "a.drc");
  ASSERT_TRUE(pc.ok()) << pc.status().error_msg_string();
  EXPECT_EQ(pc.value()->num_points(), 0u);

  ASSERT_TRUE(write_vdb_points(none, d / "a.vdb").is_ok());
  openvdb::initialize();
  openvdb::io::File file(d / "a.vdb");
  file.open();
  auto grid = openvdb::gridPtrCast<openvdb::points::PointDataGrid>(file.readGrid("points"));
  file.close();
  ASSERT_TRUE(grid);
  EXPECT_EQ(openvdb::points::pointCount(grid->tree()), 0u);
}

}  // namespace
}  // namespace hv
