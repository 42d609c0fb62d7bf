// The image plugin (store/image/image_file.h) over OpenImageIO: built as hv_image_oiio.so, the
// one hv object that links OIIO, loaded by image_plugin() on first use.
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <cstring>

#include "store/base/one_line.h"
#include "store/image/image_file.h"
#include "store/image/oiio/ocio_colour.h"

namespace hv {
namespace {

namespace OIIO = OIIO_NAMESPACE;

OIIO::TypeDesc to_oiio(PixelType t) {
  switch (t) {
    case PixelType::kUInt8:
      return OIIO::TypeDesc::UINT8;
    case PixelType::kUInt16:
      return OIIO::TypeDesc::UINT16;
    case PixelType::kUInt32:
      return OIIO::TypeDesc::UINT32;
    case PixelType::kHalf:
      return OIIO::TypeDesc::HALF;
    case PixelType::kFloat:
      return OIIO::TypeDesc::FLOAT;
    case PixelType::kDouble:
      return OIIO::TypeDesc::DOUBLE;
    case PixelType::kOther:
      break;
  }
  return OIIO::TypeDesc::UNKNOWN;
}

PixelType from_oiio(OIIO::TypeDesc t) {
  if (t == OIIO::TypeDesc::UINT8) return PixelType::kUInt8;
  if (t == OIIO::TypeDesc::UINT16) return PixelType::kUInt16;
  if (t == OIIO::TypeDesc::UINT32) return PixelType::kUInt32;
  if (t == OIIO::TypeDesc::HALF) return PixelType::kHalf;
  if (t == OIIO::TypeDesc::FLOAT) return PixelType::kFloat;
  if (t == OIIO::TypeDesc::DOUBLE) return PixelType::kDouble;
  return PixelType::kOther;
}

class OiioReader : public ImageReader {
 public:
  explicit OiioReader(std::unique_ptr<OIIO::ImageInput> in) : in_(std::move(in)) {
    const OIIO::ImageSpec& spec = in_->spec();
    info_.width = spec.width;
    info_.height = spec.height;
    info_.channels = spec.nchannels;
    info_.type = from_oiio(spec.format);
    info_.type_name = spec.format.c_str();
  }
  const ImageInfo& info() const override { return info_; }
  bool read(int nchannels, PixelType as, void* data, std::string* error) override {
    if (in_->read_image(0, 0, 0, nchannels, to_oiio(as), data)) return true;
    *error = one_line(in_->geterror());
    return false;
  }

 private:
  std::unique_ptr<OIIO::ImageInput> in_;
  ImageInfo info_;
};

OIIO::ImageSpec to_spec(const ImageWriteSpec& w) {
  OIIO::ImageSpec spec(w.width, w.height, w.channels, to_oiio(w.type));
  if (!w.channel_names.empty()) spec.channelnames = w.channel_names;
  if (w.unassociated_alpha) spec.attribute("oiio:UnassociatedAlpha", 1);
  if (w.zip) spec.attribute("compression", "zip");
  if (!w.date_time.empty()) spec.attribute("DateTime", w.date_time);
  return spec;
}

class OiioPlugin : public ImagePlugin {
 public:
  std::unique_ptr<ImageReader> open(const std::string& path, std::string* error) override {
    auto in = OIIO::ImageInput::open(path);
    if (!in) {
      *error = one_line(OIIO::geterror());
      return nullptr;
    }
    return std::make_unique<OiioReader>(std::move(in));
  }

  bool write_file(const std::string& path, const ImageWriteSpec& w, const void* data,
                  std::string* error) override {
    auto out = OIIO::ImageOutput::create(path);
    if (!out) {
      *error = "no image writer (" + one_line(OIIO::geterror()) + ")";
      return false;
    }
    if (!out->open(path, to_spec(w)) || !out->write_image(to_oiio(w.type), data) || !out->close()) {
      *error = one_line(out->geterror());
      return false;
    }
    return true;
  }

  bool encode(const std::string& format, const ImageWriteSpec& w, const void* data,
              std::string* bytes, std::string* error) override {
    std::vector<unsigned char> buf;
    OIIO::Filesystem::IOVecOutput memory(buf);
    auto out = OIIO::ImageOutput::create(format);
    if (!out || !out->set_ioproxy(&memory) || !out->open("memory." + format, to_spec(w)) ||
        !out->write_image(to_oiio(w.type), data) || !out->close()) {
      *error = one_line(out ? out->geterror() : OIIO::geterror());
      return false;
    }
    bytes->assign(reinterpret_cast<const char*>(buf.data()), buf.size());
    return true;
  }

  bool colour_config(const std::string& config, ColourConfigInfo* out,
                     std::string* error) override {
    return ocio_config_info(config, out, error);
  }

  bool convert_colour(const std::string& config, const std::string& from, const std::string& to,
                      float* rgb, size_t pixels, std::string* error) override {
    return ocio_convert(config, from, to, rgb, pixels, error);
  }

  bool display_colour(const std::string& config, const std::string& from,
                      const std::string& display, const std::string& view, float* rgb,
                      size_t pixels, std::string* error) override {
    return ocio_display(config, from, display, view, rgb, pixels, error);
  }
};

}  // namespace
}  // namespace hv

extern "C" __attribute__((visibility("default"))) hv::ImagePlugin* hv_image_plugin_v2() {
  static hv::OiioPlugin plugin;
  return &plugin;
}
