#pragma once
// What hv's own readers (png.cpp, jpeg.cpp, exr.cpp) share: the file's native pixels,
// OpenImageIO's conversions of them to the asked-for type, and the reader base that decodes
// into them. The conversions are OpenImageIO's, measured against it value by value (an
// integer level to float is a multiplication by the reciprocal of the range; float to
// integer clamps and adds a half; a wider integer type goes through float), so a store
// ingested either way is the same. Internal to store/image/.
#include <memory>
#include <string>
#include <vector>

#include "store/image/image_file.h"

namespace hv::image_direct {

// The file's pixels, native type, interleaved: uint8, uint16 or float.
struct Native {
  PixelType type = PixelType::kOther;
  std::vector<uint8_t> u8;
  std::vector<uint16_t> u16;
  std::vector<float> f32;
};

// Channels [0, nchannels) of `n` pixels of `src` (with `channels` each) as `as`; false
// when OIIO's conversion between the two types is not one of those below.
bool convert(const Native& src, int channels, size_t n, int nchannels, PixelType as, void* out);

// Sets *error to `what`; false.
inline bool fail(const std::string& what, std::string* error) {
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
    if (nchannels < 1 || nchannels > info_.channels)
      return fail("asked for " + std::to_string(nchannels) + " channels", error);
    Native px;
    if (!decode(&px, error)) return false;
    const size_t n = static_cast<size_t>(info_.width) * info_.height;
    if (!convert(px, info_.channels, n, nchannels, as, data))
      return fail("no conversion to the type asked for", error);
    return true;
  }

 protected:
  virtual bool decode(Native* px, std::string* error) = 0;
  ImageInfo info_;
};

// One format's reader of path, or null: *handled false (a variant left to the plugin) or
// *handled true with a one-line *error (the file is this format but cannot be decoded).
std::unique_ptr<ImageReader> open_png(const std::string& path, bool* handled, std::string* error);
std::unique_ptr<ImageReader> open_jpeg(const std::string& path, bool* handled, std::string* error);
std::unique_ptr<ImageReader> open_exr(const std::string& path, bool* handled, std::string* error);

// 1-4 channels of 8 or 16 bits (grey, grey + alpha, RGB, RGBA) as PNG bytes.
bool encode_png(int width, int height, int channels, int depth, const void* data, bool srgb,
                PngCompression compression, std::string* bytes, std::string* error);
// The files `write_direct_image` writes, one format each; false with a one-line *error.
bool write_png_file(const std::string& path, const ImageWriteSpec& w, const void* data,
                    std::string* error);
bool write_exr_file(const std::string& path, const ImageWriteSpec& w, const void* data,
                    std::string* error);

}  // namespace hv::image_direct
