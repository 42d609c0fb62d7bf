#pragma once
// Image files in every format OpenImageIO reads or writes, behind a plugin
// (hv_image_oiio.so) that is loaded the first time a process touches an image. OIIO's
// Debian build pulls in about 260 shared libraries (GDAL, OpenCV, libavcodec, Poppler...),
// which cost every process that links it 0.4-0.6 s and 100 MiB before main(); through
// this seam only the commands that decode or encode images pay that (issue 12,
// docs/PERFORMANCE.md "Start-up").
//
// store/base/plugin.h says where the plugin is looked for. Thread-safety: image_plugin()
// may be called from any thread; a reader is used by one thread at a time; the plugin's
// write and encode are safe to call concurrently.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "store/base/status.h"

namespace hv {

// The pixel types hv asks for or meets; kOther is any type hv does not read (int8, int64...).
enum class PixelType { kUInt8, kUInt16, kUInt32, kHalf, kFloat, kDouble, kOther };

inline bool is_float_type(PixelType t) {
  return t == PixelType::kHalf || t == PixelType::kFloat || t == PixelType::kDouble;
}

// The header of an image file's first subimage.
struct ImageInfo {
  int width = 0;
  int height = 0;
  int channels = 0;
  PixelType type = PixelType::kOther;
  std::string type_name;  // as OpenImageIO names it ("uint8", "half"), for messages
};

// An open image file.
class ImageReader {
 public:
  virtual ~ImageReader() = default;
  virtual const ImageInfo& info() const = 0;
  // Channels [0, nchannels) of every pixel, row by row, converted to `as` (an integer
  // file read as a wider integer type is scaled to its full range, as OIIO does). False
  // with a one-line *error on a truncated or corrupt file.
  virtual bool read(int nchannels, PixelType as, void* data, std::string* error) = 0;
};

// What to write: `channels` interleaved values of `type` per pixel.
struct ImageWriteSpec {
  int width = 0;
  int height = 0;
  int channels = 0;
  PixelType type = PixelType::kUInt8;
  std::vector<std::string> channel_names;  // empty: the format's defaults
  bool unassociated_alpha = false;         // the 4th channel is straight alpha
  bool zip = false;                        // EXR: zip compression
  std::string date_time;                   // a fixed "DateTime", so equal input gives equal bytes
};

// An OpenColorIO configuration as the plugin reads it (OIIO's ColorConfig): an .ocio
// file, or "" for the one $OCIO names, else OIIO's built-in set ("linear", "sRGB",
// "Rec709"...).
struct ColourConfigInfo {
  std::string name;                   // the file, or "built-in"
  std::vector<std::string> spaces;    // its colour spaces
  std::string scene_linear;           // the space of its scene_linear role; "" if it has none
  std::vector<std::string> displays;  // its displays, the default first
};

// The plugin's interface (its entry point hv_image_plugin_v2 returns the one instance).
class ImagePlugin {
 public:
  virtual ~ImagePlugin() = default;
  // Null with a one-line *error when the file cannot be opened or decoded.
  virtual std::unique_ptr<ImageReader> open(const std::string& path, std::string* error) = 0;
  // The image, in the format named by path's extension, to path.
  virtual bool write_file(const std::string& path, const ImageWriteSpec& spec, const void* data,
                          std::string* error) = 0;
  // The image in `format` ("png", "exr") into *bytes.
  virtual bool encode(const std::string& format, const ImageWriteSpec& spec, const void* data,
                      std::string* bytes, std::string* error) = 0;
  // The configuration `config` ("" as above); false with a one-line *error when it
  // cannot be read. Configurations are read once a process and kept.
  virtual bool colour_config(const std::string& config, ColourConfigInfo* out,
                             std::string* error) = 0;
  // `pixels` RGB triples converted in place from colour space `from` to `to` of
  // `config`; false with a one-line *error naming a space the config lacks.
  virtual bool convert_colour(const std::string& config, const std::string& from,
                              const std::string& to, float* rgb, size_t pixels,
                              std::string* error) = 0;
  // The same through the config's display transform: from colour space `from` to
  // `display` seen through `view` ("" = the display's default view).
  virtual bool display_colour(const std::string& config, const std::string& from,
                              const std::string& display, const std::string& view, float* rgb,
                              size_t pixels, std::string* error) = 0;
};

// The plugin, loaded on the first call (later calls return the same one or the same error).
Status image_plugin(ImagePlugin** out);

// path opened and its header read: PNG, JPEG and EXR files of the usual kinds by hv's
// own decoders (store/image/image_direct.h), which give the pixels OIIO gives without
// loading it; every other file through the plugin. Null with a one-line *error.
std::unique_ptr<ImageReader> open_image_reader(const std::string& path, std::string* error);

// The same as a Status; errors name path.
Status open_image_file(const std::string& path, std::unique_ptr<ImageReader>* out);

// How zlib compresses a PNG's filtered rows. kFast: run-length matches only (Z_RLE), 5-7x
// faster than kSmall on rendered frames, their files up to 6 % smaller (synthetic) to 10 %
// larger (real footage); kSmall: zlib level 6, libpng's default (docs/rendering.md).
enum class PngCompression { kFast, kSmall };

// An 8-bit straight-alpha RGBA image as PNG bytes (libpng directly; no plugin), with the
// sRGB chunk when `srgb`; false with a one-line *error.
bool encode_png_rgba8(int width, int height, const uint8_t* rgba, bool srgb,
                      PngCompression compression, std::string* bytes, std::string* error);

// data written to path through the plugin; errors name path.
Status write_image_file(const std::string& path, const ImageWriteSpec& spec, const void* data);

// The working space of OpenColorIO config `config` ("" as ColourConfigInfo says): the
// space `named`, else the config's scene_linear role; the message says which is missing
// (callers put the key's location in front).
Status ocio_working_space(const std::string& config, const std::string& named,
                          ColourConfigInfo* info, std::string* working);

}  // namespace hv
