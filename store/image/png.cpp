// PNG read and written with libpng (store/image/decoded_reader.h). Every function that
// calls libpng sets its own setjmp and holds no object with a destructor across it.
#include <png.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <vector>

#include "store/base/one_line.h"
#include "store/image/decoded_reader.h"

namespace hv::image_direct {
namespace {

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
  if ((colour != PNG_COLOR_TYPE_GRAY && colour != PNG_COLOR_TYPE_RGB) ||
      (*depth != 8 && *depth != 16) || png_get_valid(st->png, st->info, PNG_INFO_tRNS)) {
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
  PngReader(std::unique_ptr<PngState> st, ImageInfo info)
      : DecodedReader(std::move(info)), st_(std::move(st)) {}

 private:
  bool decode(Native* px, std::string* error) override {
    if (read_) return fail("PNG: read once already", error);  // libpng reads a stream once
    read_ = true;
    px->type = info_.type;
    const size_t n = static_cast<size_t>(info_.width) * info_.height,
                 row = static_cast<size_t>(info_.width) * info_.channels;
    std::vector<png_bytep> rows(info_.height);
    if (info_.type == PixelType::kUInt8) {
      px->u8.resize(n * info_.channels);
      for (int y = 0; y < info_.height; ++y) rows[y] = px->u8.data() + y * row;
    } else {
      px->u16.resize(n * info_.channels);
      for (int y = 0; y < info_.height; ++y)
        rows[y] = reinterpret_cast<png_bytep>(px->u16.data() + y * row);
    }
    return png_pixels(st_.get(), &rows) || fail(std::string("PNG: ") + st_->message, error);
  }
  std::unique_ptr<PngState> st_;
  bool read_ = false;
};

struct PngOut {
  std::string* bytes;
  char message[200] = "";
};

void png_write_fn(png_structp png, png_bytep data, png_size_t n) {
  static_cast<PngOut*>(png_get_io_ptr(png))->bytes->append(reinterpret_cast<const char*>(data), n);
}
void png_flush_fn(png_structp) {}
void png_write_error_fn(png_structp png, png_const_charp msg) {
  std::snprintf(static_cast<PngOut*>(png_get_error_ptr(png))->message, sizeof(PngOut::message),
                "%s", msg);
  png_longjmp(png, 1);
}

// Runs libpng; the rows and structs are the caller's (nothing with a destructor here).
bool png_encode(png_structp png, png_infop info, PngOut* out, int w, int h, int colour, int depth,
                bool srgb, PngCompression compression, png_bytep* rows) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_set_write_fn(png, out, png_write_fn, png_flush_fn);
  png_set_compression_level(png, 6);
  if (compression == PngCompression::kFast) png_set_compression_strategy(png, Z_RLE);
  png_set_IHDR(png, info, static_cast<png_uint_32>(w), static_cast<png_uint_32>(h), depth, colour,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  if (srgb) png_set_sRGB_gAMA_and_cHRM(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
  png_write_info(png, info);
  if (depth == 16) png_set_swap(png);  // PNG is big-endian
  png_write_image(png, rows);
  png_write_end(png, nullptr);
  return true;
}

}  // namespace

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

// 1-4 channels of 8 or 16 bits (grey, grey + alpha, RGB, RGBA) as PNG bytes.
bool encode_png(int width, int height, int channels, int depth, const void* data, bool srgb,
                PngCompression compression, std::string* bytes, std::string* error) {
  static const int kColour[5] = {0, PNG_COLOR_TYPE_GRAY, PNG_COLOR_TYPE_GRAY_ALPHA,
                                 PNG_COLOR_TYPE_RGB, PNG_COLOR_TYPE_RGB_ALPHA};
  if (width <= 0 || height <= 0 || channels < 1 || channels > 4 || (depth != 8 && depth != 16)) {
    *error = "PNG: " + std::to_string(width) + "x" + std::to_string(height) + ", " +
             std::to_string(channels) + " channels of " + std::to_string(depth) +
             " bits cannot be written";
    return false;
  }
  PngOut out{bytes};
  bytes->clear();
  png_structp png =
      png_create_write_struct(PNG_LIBPNG_VER_STRING, &out, png_write_error_fn, png_warning_fn);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  const size_t row = static_cast<size_t>(width) * channels * (depth / 8);
  std::vector<png_bytep> rows(static_cast<size_t>(height));
  for (int y = 0; y < height; ++y)
    rows[y] = const_cast<png_bytep>(static_cast<const uint8_t*>(data) + y * row);
  const bool ok = info && png_encode(png, info, &out, width, height, kColour[channels], depth, srgb,
                                     compression, rows.data());
  if (!ok) *error = std::string("PNG: ") + (info ? out.message : "out of memory");
  png_destroy_write_struct(&png, info ? &info : nullptr);
  return ok;
}

bool write_png_file(const std::string& path, const ImageWriteSpec& w, const void* data,
                    std::string* error) {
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

}  // namespace hv::image_direct
