// hv's own PNG, JPEG and EXR decoders (store/image/image_direct.h) give the pixels
// OpenImageIO gives for the same file, bit for bit, for every type a caller asks; what they
// leave to the plugin (alpha PNGs) still opens through open_image_reader; and the files
// hv's own writers make read back in OIIO as the values written.
#include "store/image/image_direct.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>

#include "tests/support/test_support.h"

namespace hv {
namespace {

size_t type_size(PixelType t) {
  return t == PixelType::kUInt8    ? 1
         : t == PixelType::kUInt16 ? 2
         : t == PixelType::kHalf   ? 2
         : t == PixelType::kDouble ? 8
                                   : 4;
}

ImageWriteSpec spec_of(int w, int h, int ch, PixelType type) {
  ImageWriteSpec spec;
  spec.width = w;
  spec.height = h;
  spec.channels = ch;
  spec.type = type;
  return spec;
}

// Writes `values` (of `type`, w x h x ch) to path through the plugin (OIIO's writers: the
// files other tools make).
void write(const std::string& path, int w, int h, int ch, PixelType type, const void* values) {
  const ImageWriteSpec spec = spec_of(w, h, ch, type);
  ImagePlugin* plugin = nullptr;
  ASSERT_TRUE(image_plugin(&plugin).is_ok());
  std::string err;
  ASSERT_TRUE(plugin->write_file(path, spec, values, &err)) << path << ": " << err;
}

// hv's own writer (write_image_file, which takes these formats without the plugin): OIIO
// reads back exactly the values written.
void expect_round_trip(const std::string& path, int w, int h, int ch, PixelType type,
                       const void* values) {
  const ImageWriteSpec spec = spec_of(w, h, ch, type);
  bool handled = false;
  std::string err;
  ASSERT_TRUE(write_direct_image(path, spec, values, &handled, &err)) << path << ": " << err;
  ASSERT_TRUE(handled);
  ImagePlugin* plugin = nullptr;
  ASSERT_TRUE(image_plugin(&plugin).is_ok());
  std::unique_ptr<ImageReader> in = plugin->open(path, &err);
  ASSERT_TRUE(in) << err;
  ASSERT_EQ(in->info().width, w);
  ASSERT_EQ(in->info().channels, ch);
  ASSERT_EQ(in->info().type, type);
  const size_t bytes = static_cast<size_t>(w) * h * ch * type_size(type);
  std::vector<uint8_t> back(bytes);
  ASSERT_TRUE(in->read(ch, type, back.data(), &err)) << err;
  EXPECT_EQ(0, std::memcmp(back.data(), values, bytes)) << path;
}

// The direct reader and the plugin's agree on the header and on every read.
void expect_same(const std::string& path, int* compared) {
  bool handled = false;
  std::string err;
  std::unique_ptr<ImageReader> direct = open_direct_image(path, &handled, &err);
  ASSERT_TRUE(direct) << path << ": " << err;
  ImagePlugin* plugin = nullptr;
  ASSERT_TRUE(image_plugin(&plugin).is_ok());
  std::unique_ptr<ImageReader> oiio = plugin->open(path, &err);
  ASSERT_TRUE(oiio) << err;
  const ImageInfo& a = direct->info();
  const ImageInfo& b = oiio->info();
  ASSERT_EQ(a.width, b.width) << path;
  ASSERT_EQ(a.height, b.height) << path;
  ASSERT_EQ(a.channels, b.channels) << path;
  ASSERT_EQ(a.type, b.type) << path;
  EXPECT_EQ(a.type_name, b.type_name) << path;
  for (PixelType as :
       {PixelType::kUInt8, PixelType::kUInt16, PixelType::kUInt32, PixelType::kFloat}) {
    if (as == PixelType::kUInt32 && is_float_type(a.type))
      continue;  // left to the plugin (no caller asks)
    for (int ch = 1; ch <= a.channels; ++ch) {
      const size_t bytes = static_cast<size_t>(a.width) * a.height * ch * type_size(as);
      std::vector<uint8_t> x(bytes), y(bytes);
      // A PNG or JPEG stream reads once: a fresh reader for each read.
      std::unique_ptr<ImageReader> d = open_direct_image(path, &handled, &err),
                                   o = plugin->open(path, &err);
      ASSERT_TRUE(d && o);
      ASSERT_TRUE(d->read(ch, as, x.data(), &err)) << path << ": " << err;
      ASSERT_TRUE(o->read(ch, as, y.data(), &err)) << path << ": " << err;
      ASSERT_EQ(0, std::memcmp(x.data(), y.data(), bytes))
          << path << " read as type " << int(as) << ", " << ch << " channels";
      ++*compared;
    }
  }
}

TEST(ImageDirect, PngJpegAndExrDecodeAsOpenImageIoDoes) {
  test::ScratchDir d("image-direct");
  const int w = 256, h = 256;
  std::mt19937 rng(3);
  std::vector<uint8_t> rgb8(w * h * 3), grey8(w * h);
  for (auto& v : rgb8) v = static_cast<uint8_t>(rng());
  for (size_t i = 0; i < grey8.size(); ++i) grey8[i] = static_cast<uint8_t>(i);
  std::vector<uint16_t> grey16(w * h), rgb16(w * h * 3);
  for (size_t i = 0; i < grey16.size(); ++i)
    grey16[i] = static_cast<uint16_t>(i);  // every 16-bit level once
  for (auto& v : rgb16) v = static_cast<uint16_t>(rng());
  std::vector<float> depth(w * h), rgbf(w * h * 3), rgbaf(w * h * 4);
  for (size_t i = 0; i < depth.size(); ++i)
    depth[i] = i % 7 == 0 ? 0.0f : 0.5f + 1e-4f * static_cast<float>(i);
  for (size_t i = 0; i < rgbf.size(); ++i)
    rgbf[i] = -0.1f + 1.3f * static_cast<float>(rng() % 100000) / 1e5f;
  for (size_t i = 0; i < rgbaf.size(); ++i) rgbaf[i] = static_cast<float>(rng() % 1000) / 999.0f;
  write(d / "rgb8.png", w, h, 3, PixelType::kUInt8, rgb8.data());
  write(d / "grey8.png", w, h, 1, PixelType::kUInt8, grey8.data());
  write(d / "grey16.png", w, h, 1, PixelType::kUInt16, grey16.data());
  write(d / "rgb16.png", w, h, 3, PixelType::kUInt16, rgb16.data());
  write(d / "rgb.jpg", w, h, 3, PixelType::kUInt8, rgb8.data());
  write(d / "grey.jpg", w, h, 1, PixelType::kUInt8, grey8.data());
  write(d / "depth.exr", w, h, 1, PixelType::kFloat, depth.data());
  write(d / "rgb.exr", w, h, 3, PixelType::kFloat, rgbf.data());
  write(d / "rgba-half.exr", w, h, 4, PixelType::kHalf,
        std::vector<uint16_t>(w * h * 4, 0x3800).data());  // 0.5
  int compared = 0;
  for (const char* f : {"rgb8.png", "grey8.png", "grey16.png", "rgb16.png", "rgb.jpg", "grey.jpg",
                        "depth.exr", "rgb.exr", "rgba-half.exr"}) {
    ASSERT_NO_FATAL_FAILURE(expect_same(d / f, &compared));
  }
  // The real footage's files: MSR's JPEG colour and 8-bit PNG depth.
  const std::string msr = test::shared_data() + "/msr_breakdancers_2cam/cam0";
  if (std::filesystem::exists(msr + "/color-cam0-f000.jpg")) {
    ASSERT_NO_FATAL_FAILURE(expect_same(msr + "/color-cam0-f000.jpg", &compared));
    ASSERT_NO_FATAL_FAILURE(expect_same(msr + "/depth-cam0-f000.png", &compared));
  }
  std::printf("[ figures  ] %d reads compared with OpenImageIO's: all bit-identical\n", compared);
  ASSERT_NO_FATAL_FAILURE(
      expect_round_trip(d / "w-rgb8.png", w, h, 3, PixelType::kUInt8, rgb8.data()));
  ASSERT_NO_FATAL_FAILURE(
      expect_round_trip(d / "w-grey16.png", w, h, 1, PixelType::kUInt16, grey16.data()));
  ASSERT_NO_FATAL_FAILURE(
      expect_round_trip(d / "w-depth.exr", w, h, 1, PixelType::kFloat, depth.data()));
  ASSERT_NO_FATAL_FAILURE(
      expect_round_trip(d / "w-rgb.exr", w, h, 3, PixelType::kFloat, rgbf.data()));
  const std::vector<uint16_t> half(w * h * 4, 0x3c00);  // 1.0
  ASSERT_NO_FATAL_FAILURE(
      expect_round_trip(d / "w-rgba-half.exr", w, h, 4, PixelType::kHalf, half.data()));
  EXPECT_GE(compared, 30);

  // An RGBA PNG (OIIO associates its alpha) is the plugin's; open_image_reader still opens it.
  std::vector<uint8_t> rgba8(w * h * 4, 128);
  write(d / "rgba8.png", w, h, 4, PixelType::kUInt8, rgba8.data());
  bool handled = true;
  std::string err;
  EXPECT_FALSE(open_direct_image(d / "rgba8.png", &handled, &err));
  EXPECT_FALSE(handled);
  EXPECT_TRUE(open_image_reader(d / "rgba8.png", &err)) << err;

  // An EXR whose header claims a vast data window is damaged, and said to be so before
  // OpenEXR allocates the offset table the header implies (8 bytes a line: 8 GiB here).
  std::string exr = test::read_text(d / "depth.exr");
  const size_t window = exr.find("dataWindow");
  ASSERT_NE(window, std::string::npos);
  const int32_t huge = (1 << 30) - 1;
  std::memcpy(&exr[window + std::strlen("dataWindow") + 1 + std::strlen("box2i") + 1 + 4 + 12],
              &huge, 4);  // ymax
  test::write_text(d / "vast.exr", exr);
  EXPECT_FALSE(open_direct_image(d / "vast.exr", &handled, &err));
  EXPECT_TRUE(handled);
  EXPECT_NE(err.find("damaged or truncated"), std::string::npos) << err;
  std::printf("vast EXR: %s\n", err.c_str());

  // A damaged file is this decoder's to report: one line, no crash.
  std::string bytes = test::read_text(d / "rgb8.png");
  test::write_text(d / "cut.png", bytes.substr(0, bytes.size() / 2));
  std::unique_ptr<ImageReader> cut = open_direct_image(d / "cut.png", &handled, &err);
  ASSERT_TRUE(cut && handled) << err;
  std::vector<uint8_t> px(w * h * 3);
  EXPECT_FALSE(cut->read(3, PixelType::kUInt8, px.data(), &err));
  EXPECT_EQ(err.find('\n'), std::string::npos) << err;
  std::printf("truncated PNG: %s\n", err.c_str());
  bytes = test::read_text(d / "rgb.jpg");
  test::write_text(d / "cut.jpg", bytes.substr(0, 200));
  cut = open_direct_image(d / "cut.jpg", &handled, &err);
  if (cut) {
    EXPECT_FALSE(cut->read(3, PixelType::kUInt8, px.data(), &err));
  }
  std::printf("truncated JPEG: %s\n", err.c_str());
}

}  // namespace
}  // namespace hv
