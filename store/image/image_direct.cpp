// PNG, JPEG and EXR decoded and written directly, without the image plugin
// (store/image/image_direct.h): the format is told from the file's first bytes or the
// path's extension; each format is its own file (png.cpp, jpeg.cpp, exr.cpp).
#include "store/image/image_direct.h"

#include <cctype>
#include <cstdio>
#include <cstring>

#include "store/image/decoded_reader.h"

namespace hv {
namespace {

bool ends_with(const std::string& s, const char* tail) {
  const size_t n = std::strlen(tail);
  if (s.size() < n) return false;
  for (size_t i = 0; i < n; ++i) {
    if (std::tolower(static_cast<unsigned char>(s[s.size() - n + i])) != tail[i]) return false;
  }
  return true;
}

}  // namespace

bool encode_png_rgba8(int width, int height, const uint8_t* rgba, bool srgb,
                      PngCompression compression, std::string* bytes, std::string* error) {
  return image_direct::encode_png(width, height, 4, 8, rgba, srgb, compression, bytes, error);
}

bool write_direct_image(const std::string& path, const ImageWriteSpec& w, const void* data,
                        bool* handled, std::string* error) {
  *handled = false;
  const bool alpha = w.channels == 2 || w.channels == 4;
  if (ends_with(path, ".png")) {
    // OIIO would un-premultiply an alpha channel not marked straight: that stays with it.
    if ((w.type != PixelType::kUInt8 && w.type != PixelType::kUInt16) || w.channels < 1 ||
        w.channels > 4 || (alpha && !w.unassociated_alpha)) {
      return false;
    }
    *handled = true;
    return image_direct::write_png_file(path, w, data, error);
  }
  if (ends_with(path, ".exr")) {
    if ((w.type != PixelType::kFloat && w.type != PixelType::kHalf) ||
        (w.channels != 1 && w.channels != 3 && w.channels != 4)) {
      return false;
    }
    *handled = true;
    return image_direct::write_exr_file(path, w, data, error);
  }
  return false;
}

std::unique_ptr<ImageReader> open_direct_image(const std::string& path, bool* handled,
                                               std::string* error) {
  *handled = false;
  unsigned char magic[4] = {0, 0, 0, 0};
  FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return nullptr;
  const size_t got = std::fread(magic, 1, 4, f);
  std::fclose(f);
  if (got < 4) return nullptr;
  if (magic[0] == 0x89 && magic[1] == 'P' && magic[2] == 'N' && magic[3] == 'G')
    return image_direct::open_png(path, handled, error);
  if (magic[0] == 0xFF && magic[1] == 0xD8 && magic[2] == 0xFF)
    return image_direct::open_jpeg(path, handled, error);
  if (magic[0] == 0x76 && magic[1] == 0x2F && magic[2] == 0x31 && magic[3] == 0x01)
    return image_direct::open_exr(path, handled, error);
  return nullptr;
}

}  // namespace hv
