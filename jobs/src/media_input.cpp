// Media files through OpenImageIO (jobs/src/media_input.h).
#include "jobs/src/media_input.h"

#include <OpenImageIO/imageio.h>

#include <filesystem>

#include "store/colour.h"

namespace hv {
namespace {

namespace OIIO = OIIO_NAMESPACE;

std::string one_line(std::string e) {  // OIIO's messages may span lines
  for (char& c : e) c = c == '\n' ? ' ' : c;
  return e;
}

// Opens `path` and reads its header: a file with pixels, or the error naming it.
Status open_image(const std::string& path, std::unique_ptr<OIIO::ImageInput>* in) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return Status::not_found(path + ": no such image file");
  *in = OIIO::ImageInput::open(path);
  if (!*in) return Status::invalid_argument(path + ": cannot read the image (" + one_line(OIIO::geterror()) + ")");
  const OIIO::ImageSpec& spec = (*in)->spec();
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0) {
    return Status::invalid_argument(path + ": the image has no pixels");
  }
  return Status::ok();
}

}  // namespace

Status check_rgb_image(const std::string& path) {
  std::unique_ptr<OIIO::ImageInput> in;
  return open_image(path, &in);
}

Status load_rgb_image(const std::string& path, RgbImage* out) {
  std::unique_ptr<OIIO::ImageInput> in;
  HV_RETURN_IF_ERROR(open_image(path, &in));
  const OIIO::ImageSpec& spec = in->spec();
  const int w = spec.width, h = spec.height, nc = spec.nchannels;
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
  if (!ok) return Status::invalid_argument(path + ": cannot decode the image (" + one_line(in->geterror()) + ")");
  return Status::ok();
}

}  // namespace hv
