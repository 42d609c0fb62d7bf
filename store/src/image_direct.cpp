// PNG, JPEG and EXR decoded directly (libpng, libjpeg-turbo, OpenEXR); see
// store/src/image_direct.h. The conversions to the asked-for type are OpenImageIO's,
// measured against it value by value (an integer level to float is a multiplication by
// the reciprocal of the range; float to integer clamps and adds a half; a wider integer
// type goes through float), so a store ingested either way is the same.
#include "store/src/image_direct.h"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfOutputFile.h>
#include <jpeglib.h>
#include <png.h>
#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <vector>

#include "store/src/one_line.h"

namespace hv {
namespace {

// The file's pixels, native type, interleaved: uint8, uint16 or float.
struct Native {
  PixelType type = PixelType::kOther;
  std::vector<uint8_t> u8;
  std::vector<uint16_t> u16;
  std::vector<float> f32;
};

// Channels [0, nchannels) of `n` pixels of `src` (with `channels` each) as `as`; false
// when OIIO's conversion between the two types is not one of those below.
bool convert(const Native& src, int channels, size_t n, int nchannels, PixelType as, void* out) {
  const size_t m = n * static_cast<size_t>(nchannels);
  auto each = [&](auto sample, auto* dst) {
    for (size_t p = 0; p < n; ++p) {
      for (int c = 0; c < nchannels; ++c) dst[p * nchannels + c] = sample(p * channels + c);
    }
  };
  auto to_float = [&](float* dst) {
    if (src.type == PixelType::kUInt8) each([&](size_t i) { return src.u8[i] * (1.0f / 255); }, dst);
    if (src.type == PixelType::kUInt16) each([&](size_t i) { return src.u16[i] * (1.0f / 65535); }, dst);
    if (src.type == PixelType::kFloat) each([&](size_t i) { return src.f32[i]; }, dst);
  };
  switch (as) {
    case PixelType::kFloat:
      to_float(static_cast<float*>(out));
      return true;
    case PixelType::kUInt8: {
      auto* dst = static_cast<uint8_t*>(out);
      if (src.type == PixelType::kUInt8) each([&](size_t i) { return src.u8[i]; }, dst);
      if (src.type == PixelType::kUInt16) {
        each([&](size_t i) { return static_cast<uint8_t>((src.u16[i] * 255u + 32767u) / 65535u); }, dst);
      }
      if (src.type == PixelType::kFloat) {
        each([&](size_t i) {
          const float v = src.f32[i];
          return static_cast<uint8_t>((v > 0 ? (v < 1 ? v : 1.0f) : 0.0f) * 255 + 0.5f);
        }, dst);
      }
      return true;
    }
    case PixelType::kUInt16: {
      auto* dst = static_cast<uint16_t*>(out);
      if (src.type == PixelType::kUInt8) each([&](size_t i) { return static_cast<uint16_t>(src.u8[i] * 257u); }, dst);
      if (src.type == PixelType::kUInt16) each([&](size_t i) { return src.u16[i]; }, dst);
      if (src.type == PixelType::kFloat) {
        each([&](size_t i) {
          const float v = src.f32[i];
          return static_cast<uint16_t>((v > 0 ? (v < 1 ? v : 1.0f) : 0.0f) * 65535 + 0.5f);
        }, dst);
      }
      return true;
    }
    case PixelType::kUInt32: {
      if (src.type == PixelType::kFloat) return false;
      std::vector<float> f(m);
      to_float(f.data());
      auto* dst = static_cast<uint32_t*>(out);
      for (size_t i = 0; i < m; ++i) dst[i] = static_cast<uint32_t>(static_cast<double>(f[i]) * 4294967295.0 + 0.5);
      return true;
    }
    default:
      return false;
  }
}

bool fail(const std::string& what, std::string* error) {
  *error = what;
  return false;
}

// What the three readers share: the header, the channel check and the conversion of the
// decoded pixels to the type asked for. A reader decodes its file into Native.
class DecodedReader : public ImageReader {
 public:
  explicit DecodedReader(ImageInfo info) : info_(std::move(info)) {}
  const ImageInfo& info() const override { return info_; }
  bool read(int nchannels, PixelType as, void* data, std::string* error) override {
    if (nchannels < 1 || nchannels > info_.channels) return fail("asked for " + std::to_string(nchannels) + " channels", error);
    Native px;
    if (!decode(&px, error)) return false;
    const size_t n = static_cast<size_t>(info_.width) * info_.height;
    if (!convert(px, info_.channels, n, nchannels, as, data)) return fail("no conversion to the type asked for", error);
    return true;
  }

 protected:
  virtual bool decode(Native* px, std::string* error) = 0;
  ImageInfo info_;
};

// ---- PNG (libpng). Every function that calls libpng sets its own setjmp and holds no
// object with a destructor across it.

struct PngState {
  FILE* file = nullptr;
  png_structp png = nullptr;
  png_infop info = nullptr;
  char message[200] = "";
  ~PngState() {
    if (png) png_destroy_read_struct(&png, info ? &info : nullptr, nullptr);
    if (file) std::fclose(file);
  }
};

void png_error_fn(png_structp png, png_const_charp msg) {
  auto* st = static_cast<PngState*>(png_get_error_ptr(png));
  std::snprintf(st->message, sizeof(st->message), "%s", msg);
  png_longjmp(png, 1);
}
void png_warning_fn(png_structp, png_const_charp) {}

// 0: read; 1: a libpng error (st->message); 2: a variant left to the plugin.
int png_header(PngState* st, png_uint_32* w, png_uint_32* h, int* depth, int* channels) {
  st->png = png_create_read_struct(PNG_LIBPNG_VER_STRING, st, png_error_fn, png_warning_fn);
  if (!st->png) return 2;
  st->info = png_create_info_struct(st->png);
  if (!st->info) return 2;
  if (setjmp(png_jmpbuf(st->png))) return 1;
  png_init_io(st->png, st->file);
  png_read_info(st->png, st->info);
  int colour = 0, interlace = 0;
  png_get_IHDR(st->png, st->info, w, h, depth, &colour, &interlace, nullptr, nullptr);
  // OIIO expands palettes and transparency to RGB(A) and associates alpha: those, and
  // low bit depths, stay with it.
  if ((colour != PNG_COLOR_TYPE_GRAY && colour != PNG_COLOR_TYPE_RGB) || (*depth != 8 && *depth != 16) ||
      png_get_valid(st->png, st->info, PNG_INFO_tRNS)) {
    return 2;
  }
  if (*depth == 16) png_set_swap(st->png);  // PNG is big-endian
  if (interlace != PNG_INTERLACE_NONE) png_set_interlace_handling(st->png);
  png_read_update_info(st->png, st->info);
  *channels = png_get_channels(st->png, st->info);
  return 0;
}

bool png_pixels(PngState* st, std::vector<png_bytep>* rows) {
  if (setjmp(png_jmpbuf(st->png))) return false;
  png_read_image(st->png, rows->data());
  png_read_end(st->png, nullptr);
  return true;
}

class PngReader : public DecodedReader {
 public:
  PngReader(std::unique_ptr<PngState> st, ImageInfo info) : DecodedReader(std::move(info)), st_(std::move(st)) {}

 private:
  bool decode(Native* px, std::string* error) override {
    if (read_) return fail("PNG: read once already", error);  // libpng reads a stream once
    read_ = true;
    px->type = info_.type;
    const size_t n = static_cast<size_t>(info_.width) * info_.height, row = static_cast<size_t>(info_.width) * info_.channels;
    std::vector<png_bytep> rows(info_.height);
    if (info_.type == PixelType::kUInt8) {
      px->u8.resize(n * info_.channels);
      for (int y = 0; y < info_.height; ++y) rows[y] = px->u8.data() + y * row;
    } else {
      px->u16.resize(n * info_.channels);
      for (int y = 0; y < info_.height; ++y) rows[y] = reinterpret_cast<png_bytep>(px->u16.data() + y * row);
    }
    return png_pixels(st_.get(), &rows) || fail(std::string("PNG: ") + st_->message, error);
  }
  std::unique_ptr<PngState> st_;
  bool read_ = false;
};

std::unique_ptr<ImageReader> open_png(const std::string& path, bool* handled, std::string* error) {
  auto st = std::make_unique<PngState>();
  st->file = std::fopen(path.c_str(), "rb");
  if (!st->file) return nullptr;  // the plugin says why
  png_uint_32 w = 0, h = 0;
  int depth = 0, channels = 0;
  const int r = png_header(st.get(), &w, &h, &depth, &channels);
  if (r == 2) return nullptr;
  *handled = true;
  if (r == 1 || w == 0 || h == 0 || w > (1u << 24) || h > (1u << 24)) {
    *error = std::string("PNG: ") + (r == 1 ? st->message : "bad image size");
    return nullptr;
  }
  ImageInfo info;
  info.width = static_cast<int>(w);
  info.height = static_cast<int>(h);
  info.channels = channels;
  info.type = depth == 16 ? PixelType::kUInt16 : PixelType::kUInt8;
  info.type_name = depth == 16 ? "uint16" : "uint8";
  return std::make_unique<PngReader>(std::move(st), info);
}

// ---- JPEG (libjpeg-turbo), the same discipline.

struct JpegState {
  jpeg_decompress_struct cinfo;
  jpeg_error_mgr jerr;
  jmp_buf jump;
  FILE* file = nullptr;
  bool created = false;
  char message[JMSG_LENGTH_MAX] = "";
  ~JpegState() {
    if (created) jpeg_destroy_decompress(&cinfo);
    if (file) std::fclose(file);
  }
};

void jpeg_error_fn(j_common_ptr c) {
  auto* st = reinterpret_cast<JpegState*>(c->client_data);
  (*c->err->format_message)(c, st->message);
  std::longjmp(st->jump, 1);
}
void jpeg_message_fn(j_common_ptr) {}

// 0: read; 1: an error (st->message); 2: left to the plugin.
int jpeg_header(JpegState* st) {
  st->cinfo.err = jpeg_std_error(&st->jerr);
  st->jerr.error_exit = jpeg_error_fn;
  st->jerr.output_message = jpeg_message_fn;
  st->cinfo.client_data = st;
  if (setjmp(st->jump)) return 1;
  jpeg_create_decompress(&st->cinfo);
  st->created = true;
  jpeg_stdio_src(&st->cinfo, st->file);
  jpeg_read_header(&st->cinfo, TRUE);
  // CMYK and YCCK (Adobe) files: OIIO converts them; they stay with it.
  if (st->cinfo.num_components != 1 && st->cinfo.num_components != 3) return 2;
  if (st->cinfo.jpeg_color_space == JCS_CMYK || st->cinfo.jpeg_color_space == JCS_YCCK) return 2;
  st->cinfo.out_color_space = st->cinfo.num_components == 1 ? JCS_GRAYSCALE : JCS_RGB;
  return 0;
}

bool jpeg_pixels(JpegState* st, uint8_t* out, size_t row_bytes) {
  if (setjmp(st->jump)) return false;
  jpeg_start_decompress(&st->cinfo);
  while (st->cinfo.output_scanline < st->cinfo.output_height) {
    JSAMPROW row = out + st->cinfo.output_scanline * row_bytes;
    jpeg_read_scanlines(&st->cinfo, &row, 1);
  }
  jpeg_finish_decompress(&st->cinfo);
  return true;
}

class JpegReader : public DecodedReader {
 public:
  JpegReader(std::unique_ptr<JpegState> st, ImageInfo info) : DecodedReader(std::move(info)), st_(std::move(st)) {}

 private:
  bool decode(Native* px, std::string* error) override {
    if (read_) return fail("JPEG: read once already", error);
    read_ = true;
    px->type = PixelType::kUInt8;
    px->u8.resize(static_cast<size_t>(info_.width) * info_.height * info_.channels);
    return jpeg_pixels(st_.get(), px->u8.data(), static_cast<size_t>(info_.width) * info_.channels) ||
           fail(std::string("JPEG: ") + st_->message, error);
  }
  std::unique_ptr<JpegState> st_;
  bool read_ = false;
};

std::unique_ptr<ImageReader> open_jpeg(const std::string& path, bool* handled, std::string* error) {
  auto st = std::make_unique<JpegState>();
  st->file = std::fopen(path.c_str(), "rb");
  if (!st->file) return nullptr;
  const int r = jpeg_header(st.get());
  if (r == 2) return nullptr;
  *handled = true;
  if (r == 1) {
    *error = std::string("JPEG: ") + st->message;
    return nullptr;
  }
  ImageInfo info;
  info.width = static_cast<int>(st->cinfo.image_width);
  info.height = static_cast<int>(st->cinfo.image_height);
  info.channels = st->cinfo.num_components;
  info.type = PixelType::kUInt8;
  info.type_name = "uint8";
  return std::make_unique<JpegReader>(std::move(st), info);
}

// ---- EXR (OpenEXR): one channel, or R, G, B (and A) in that order, as OIIO orders them;
// the data window must be the display window.

class ExrReader : public DecodedReader {
 public:
  ExrReader(std::unique_ptr<Imf::InputFile> file, std::vector<std::string> names, ImageInfo info)
      : DecodedReader(std::move(info)), file_(std::move(file)), names_(std::move(names)) {}

 private:
  bool decode(Native* px, std::string* error) override {
    px->type = PixelType::kFloat;
    const size_t n = static_cast<size_t>(info_.width) * info_.height, ch = names_.size();
    px->f32.assign(n * ch, 0.0f);
    try {
      Imf::FrameBuffer fb;
      for (size_t c = 0; c < ch; ++c) {
        fb.insert(names_[c], Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(px->f32.data() + c), sizeof(float) * ch,
                                        sizeof(float) * ch * info_.width));
      }
      file_->setFrameBuffer(fb);
      file_->readPixels(0, info_.height - 1);
    } catch (const std::exception& e) {
      return fail(one_line(std::string("EXR: ") + e.what()), error);
    }
    return true;
  }
  std::unique_ptr<Imf::InputFile> file_;
  std::vector<std::string> names_;
};

// OpenEXR reads a file's whole chunk offset table (8 bytes a chunk) when it opens it, so a
// damaged header claiming a vast data window would have it allocate gigabytes. The table
// is stored in the file: a file shorter than it is damaged, whatever its header says. The
// header is walked here (name, type, size, value per attribute) for the data window, the
// compression (lines a chunk) and the tile size. False with *error when the file cannot
// hold its table; true when it can, or when the header cannot be walked (OpenEXR then
// reports it). *deep and *multipart: the version field's flags (a multi-part file's
// headers are not walked).
bool exr_offsets_fit(const std::string& path, bool* deep, bool* multipart, std::string* error) {
  FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return true;
  std::vector<unsigned char> head(1 << 16);
  const size_t got = std::fread(head.data(), 1, head.size(), f);
  std::fseek(f, 0, SEEK_END);
  const long size = std::ftell(f);
  std::fclose(f);
  auto i32 = [&](size_t at) {
    return static_cast<int32_t>(head[at] | head[at + 1] << 8 | head[at + 2] << 16 | static_cast<uint32_t>(head[at + 3]) << 24);
  };
  if (got < 8) return true;
  *deep = i32(4) & 0x800, *multipart = i32(4) & 0x1000;
  if (*multipart) return true;
  size_t at = 8;
  int64_t ymin = 0, ymax = -1, xmin = 0, xmax = -1, tile_x = 0, tile_y = 0;
  int lines = 1;
  bool ended = false;
  while (at < got) {
    if (head[at] == 0) {
      ended = true;
      ++at;
      break;
    }
    const size_t name_end = std::find(head.begin() + at, head.begin() + got, 0) - head.begin();
    const size_t type_end = name_end + 1 < got ? std::find(head.begin() + name_end + 1, head.begin() + got, 0) - head.begin() : got;
    if (type_end + 5 > got) return true;
    const std::string name(head.begin() + at, head.begin() + name_end);
    const int32_t n = i32(type_end + 1);
    const size_t value = type_end + 5;
    if (n < 0 || value + n > got) return true;
    if (name == "dataWindow" && n == 16) xmin = i32(value), ymin = i32(value + 4), xmax = i32(value + 8), ymax = i32(value + 12);
    if (name == "compression" && n == 1) {
      static const int kLines[10] = {1, 1, 1, 16, 32, 16, 32, 32, 32, 256};  // NO, RLE, ZIPS, ZIP, PIZ, PXR24, B44, B44A, DWAA, DWAB
      lines = head[value] < 10 ? kLines[head[value]] : 1;
    }
    if (name == "tiles" && n >= 8) tile_x = static_cast<uint32_t>(i32(value)), tile_y = static_cast<uint32_t>(i32(value + 4));
    at = value + static_cast<size_t>(n);
  }
  if (!ended || ymax < ymin || xmax < xmin) return true;
  const int64_t h = ymax - ymin + 1, w = xmax - xmin + 1;
  const int64_t chunks = tile_x > 0 && tile_y > 0 ? ((w + tile_x - 1) / tile_x) * ((h + tile_y - 1) / tile_y) : (h + lines - 1) / lines;
  if (static_cast<int64_t>(at) + 8 * chunks <= size) return true;
  *error = "EXR: the file (" + std::to_string(size) + " bytes) is shorter than the offset table of its " +
           std::to_string(w) + "x" + std::to_string(h) + " data window: damaged or truncated";
  return false;
}

std::unique_ptr<ImageReader> open_exr(const std::string& path, bool* handled, std::string* error) {
  bool deep = false, multipart = false;  // open_direct_image checked the magic number
  if (!exr_offsets_fit(path, &deep, &multipart, error)) {  // before OpenEXR (or OIIO, for a deep file) allocates it
    *handled = true;
    return nullptr;
  }
  if (deep || multipart) return nullptr;
  std::unique_ptr<Imf::InputFile> file;
  try {
    file = std::make_unique<Imf::InputFile>(path.c_str(), 1);
  } catch (const std::exception&) {
    return nullptr;  // the plugin reports a damaged header in its own words
  }
  const Imf::Header& h = file->header();
  if (h.dataWindow() != h.displayWindow() || h.dataWindow().min.x != 0 || h.dataWindow().min.y != 0) return nullptr;
  std::vector<std::string> names;
  Imf::PixelType type = Imf::FLOAT;
  bool mixed = false;
  for (auto it = h.channels().begin(); it != h.channels().end(); ++it) {
    if (!names.empty() && it.channel().type != type) mixed = true;
    type = it.channel().type;
    names.push_back(it.name());
    if (it.channel().xSampling != 1 || it.channel().ySampling != 1) return nullptr;
  }
  const bool rgb = names == std::vector<std::string>{"B", "G", "R"}, rgba = names == std::vector<std::string>{"A", "B", "G", "R"};
  if (mixed || type == Imf::UINT || !(names.size() == 1 || rgb || rgba)) return nullptr;
  if (rgb) names = {"R", "G", "B"};
  if (rgba) names = {"R", "G", "B", "A"};
  *handled = true;
  (void)error;
  ImageInfo info;
  info.width = h.dataWindow().max.x + 1;
  info.height = h.dataWindow().max.y + 1;
  info.channels = static_cast<int>(names.size());
  info.type = type == Imf::HALF ? PixelType::kHalf : PixelType::kFloat;
  info.type_name = type == Imf::HALF ? "half" : "float";
  return std::make_unique<ExrReader>(std::move(file), std::move(names), info);
}

// ---- PNG encoding into memory.

struct PngOut {
  std::string* bytes;
  char message[200] = "";
};

void png_write_fn(png_structp png, png_bytep data, png_size_t n) {
  static_cast<PngOut*>(png_get_io_ptr(png))->bytes->append(reinterpret_cast<const char*>(data), n);
}
void png_flush_fn(png_structp) {}
void png_write_error_fn(png_structp png, png_const_charp msg) {
  std::snprintf(static_cast<PngOut*>(png_get_error_ptr(png))->message, sizeof(PngOut::message), "%s", msg);
  png_longjmp(png, 1);
}

// Runs libpng; the rows and structs are the caller's (nothing with a destructor here).
bool png_encode(png_structp png, png_infop info, PngOut* out, int w, int h, int colour, int depth, bool srgb,
                PngCompression compression, png_bytep* rows) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_set_write_fn(png, out, png_write_fn, png_flush_fn);
  png_set_compression_level(png, 6);
  if (compression == PngCompression::kFast) png_set_compression_strategy(png, Z_RLE);
  png_set_IHDR(png, info, static_cast<png_uint_32>(w), static_cast<png_uint_32>(h), depth, colour, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  if (srgb) png_set_sRGB_gAMA_and_cHRM(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
  png_write_info(png, info);
  if (depth == 16) png_set_swap(png);  // PNG is big-endian
  png_write_image(png, rows);
  png_write_end(png, nullptr);
  return true;
}

// 1-4 channels of 8 or 16 bits (grey, grey + alpha, RGB, RGBA) as PNG bytes.
bool encode_png(int width, int height, int channels, int depth, const void* data, bool srgb,
                PngCompression compression, std::string* bytes, std::string* error) {
  static const int kColour[5] = {0, PNG_COLOR_TYPE_GRAY, PNG_COLOR_TYPE_GRAY_ALPHA, PNG_COLOR_TYPE_RGB,
                                 PNG_COLOR_TYPE_RGB_ALPHA};
  if (width <= 0 || height <= 0 || channels < 1 || channels > 4 || (depth != 8 && depth != 16)) {
    *error = "PNG: " + std::to_string(width) + "x" + std::to_string(height) + ", " + std::to_string(channels) +
             " channels of " + std::to_string(depth) + " bits cannot be written";
    return false;
  }
  PngOut out{bytes};
  bytes->clear();
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &out, png_write_error_fn, png_warning_fn);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  const size_t row = static_cast<size_t>(width) * channels * (depth / 8);
  std::vector<png_bytep> rows(static_cast<size_t>(height));
  for (int y = 0; y < height; ++y) rows[y] = const_cast<png_bytep>(static_cast<const uint8_t*>(data) + y * row);
  const bool ok =
      info && png_encode(png, info, &out, width, height, kColour[channels], depth, srgb, compression, rows.data());
  if (!ok) *error = std::string("PNG: ") + (info ? out.message : "out of memory");
  png_destroy_write_struct(&png, info ? &info : nullptr);
  return ok;
}

bool ends_with(const std::string& s, const char* tail) {
  const size_t n = std::strlen(tail);
  if (s.size() < n) return false;
  for (size_t i = 0; i < n; ++i) {
    if (std::tolower(static_cast<unsigned char>(s[s.size() - n + i])) != tail[i]) return false;
  }
  return true;
}

bool write_png_file(const std::string& path, const ImageWriteSpec& w, const void* data, std::string* error) {
  std::string bytes;
  if (!encode_png(w.width, w.height, w.channels, w.type == PixelType::kUInt8 ? 8 : 16, data, false,
                  PngCompression::kSmall, &bytes, error)) {
    return false;
  }
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return fail(std::strerror(errno), error);
  const bool wrote = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  const int err = errno;
  if (std::fclose(f) != 0 || !wrote) return fail(std::strerror(wrote ? errno : err), error);
  return true;
}

bool write_exr_file(const std::string& path, const ImageWriteSpec& w, const void* data, std::string* error) {
  std::vector<std::string> names = w.channel_names;
  if (names.empty()) {
    names = w.channels == 1 ? std::vector<std::string>{"Y"} : std::vector<std::string>{"R", "G", "B", "A"};
    names.resize(static_cast<size_t>(w.channels));
  }
  if (static_cast<int>(names.size()) != w.channels) return fail("EXR: channel names do not match the channels", error);
  try {
    Imf::Header header(w.width, w.height);
    header.compression() = Imf::ZIP_COMPRESSION;
    const Imf::PixelType type = w.type == PixelType::kFloat ? Imf::FLOAT : Imf::HALF;
    const size_t size = w.type == PixelType::kFloat ? 4 : 2, px = size * static_cast<size_t>(w.channels);
    Imf::FrameBuffer fb;
    for (int c = 0; c < w.channels; ++c) {
      header.channels().insert(names[c], Imf::Channel(type));
      char* base = const_cast<char*>(static_cast<const char*>(data)) + c * size;
      fb.insert(names[c], Imf::Slice(type, base, px, px * w.width));
    }
    Imf::OutputFile file(path.c_str(), header, 1);
    file.setFrameBuffer(fb);
    file.writePixels(w.height);
  } catch (const std::exception& e) {
    return fail(one_line(std::string("EXR: ") + e.what()), error);
  }
  return true;
}

}  // namespace

bool encode_png_rgba8(int width, int height, const uint8_t* rgba, bool srgb, PngCompression compression,
                      std::string* bytes, std::string* error) {
  return encode_png(width, height, 4, 8, rgba, srgb, compression, bytes, error);
}

bool write_direct_image(const std::string& path, const ImageWriteSpec& w, const void* data, bool* handled,
                        std::string* error) {
  *handled = false;
  const bool alpha = w.channels == 2 || w.channels == 4;
  if (ends_with(path, ".png")) {
    // OIIO would un-premultiply an alpha channel not marked straight: that stays with it.
    if ((w.type != PixelType::kUInt8 && w.type != PixelType::kUInt16) || w.channels < 1 || w.channels > 4 ||
        (alpha && !w.unassociated_alpha)) {
      return false;
    }
    *handled = true;
    return write_png_file(path, w, data, error);
  }
  if (ends_with(path, ".exr")) {
    if ((w.type != PixelType::kFloat && w.type != PixelType::kHalf) ||
        (w.channels != 1 && w.channels != 3 && w.channels != 4)) {
      return false;
    }
    *handled = true;
    return write_exr_file(path, w, data, error);
  }
  return false;
}

std::unique_ptr<ImageReader> open_direct_image(const std::string& path, bool* handled, std::string* error) {
  *handled = false;
  unsigned char magic[4] = {0, 0, 0, 0};
  FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return nullptr;
  const size_t got = std::fread(magic, 1, 4, f);
  std::fclose(f);
  if (got < 4) return nullptr;
  if (magic[0] == 0x89 && magic[1] == 'P' && magic[2] == 'N' && magic[3] == 'G') return open_png(path, handled, error);
  if (magic[0] == 0xFF && magic[1] == 0xD8 && magic[2] == 0xFF) return open_jpeg(path, handled, error);
  if (magic[0] == 0x76 && magic[1] == 0x2F && magic[2] == 0x31 && magic[3] == 0x01) return open_exr(path, handled, error);
  return nullptr;
}

}  // namespace hv
