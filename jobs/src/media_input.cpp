// Media files through OpenImageIO (jobs/src/media_input.h).
#include "jobs/src/media_input.h"

#include <OpenImageIO/imageio.h>

#include <filesystem>

#include "store/colour.h"

namespace hv {

Status load_rgb_image(const std::string& path, RgbImage* out) {
  namespace OIIO = OIIO_NAMESPACE;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return Status::not_found(path + ": no such image file");
  auto in = OIIO::ImageInput::open(path);
  if (!in) {
    std::string e = OIIO::geterror();
    for (char& c : e) c = c == '\n' ? ' ' : c;
    return Status::invalid_argument(path + ": cannot read the image (" + e + ")");
  }
  const OIIO::ImageSpec& spec = in->spec();
  const int w = spec.width, h = spec.height, nc = spec.nchannels;
  if (w <= 0 || h <= 0 || nc <= 0) return Status::invalid_argument(path + ": the image has no pixels");
  const bool linear = spec.format.basetype == OIIO::TypeDesc::FLOAT || spec.format.basetype == OIIO::TypeDesc::HALF ||
                      spec.format.basetype == OIIO::TypeDesc::DOUBLE;
  const size_t n = static_cast<size_t>(w) * h;
  out->width = w;
  out->height = h;
  out->rgb.assign(3 * n, 0);
  auto channel = [&](int c) { return nc >= 3 ? c : 0; };  // grey: replicated
  bool ok = false;
  if (linear) {
    std::vector<float> px(n * nc);
    ok = in->read_image(0, 0, 0, nc, OIIO::TypeDesc::FLOAT, px.data());
    for (size_t i = 0; ok && i < n; ++i) {
      for (int c = 0; c < 3; ++c) out->rgb[3 * i + c] = linear_to_srgb8(px[i * nc + channel(c)]);
    }
  } else {
    std::vector<uint8_t> px(n * nc);
    ok = in->read_image(0, 0, 0, nc, OIIO::TypeDesc::UINT8, px.data());
    for (size_t i = 0; ok && i < n; ++i) {
      for (int c = 0; c < 3; ++c) out->rgb[3 * i + c] = px[i * nc + channel(c)];
    }
  }
  if (!ok) {
    std::string e = in->geterror();
    for (char& c : e) c = c == '\n' ? ' ' : c;
    return Status::invalid_argument(path + ": cannot decode the image (" + e + ")");
  }
  return Status::ok();
}

}  // namespace hv
