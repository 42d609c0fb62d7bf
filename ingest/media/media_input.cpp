// Media files through OpenImageIO (ingest/media/media_input.h).
#include "ingest/media/media_input.h"

#include <filesystem>

#include "store/image/image_file.h"
#include "store/model/colour.h"

namespace hv {
namespace {

// Opens `path` and reads its header: a file with pixels, or the error naming it.
Status open_image(const std::string& path, std::unique_ptr<ImageReader>* in) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    return Status::not_found(path + ": no such image file");
  ImagePlugin* plugin = nullptr;
  HV_RETURN_IF_ERROR(image_plugin(&plugin));
  std::string err;
  *in = plugin->open(path, &err);
  if (!*in) return Status::invalid_argument(path + ": cannot read the image (" + err + ")");
  const ImageInfo& spec = (*in)->info();
  if (spec.width <= 0 || spec.height <= 0 || spec.channels <= 0) {
    return Status::invalid_argument(path + ": the image has no pixels");
  }
  return Status::ok();
}

}  // namespace

Status check_rgb_image(const std::string& path) {
  std::unique_ptr<ImageReader> in;
  return open_image(path, &in);
}

Status load_rgb_image(const std::string& path, RgbImage* out) {
  std::unique_ptr<ImageReader> in;
  HV_RETURN_IF_ERROR(open_image(path, &in));
  const ImageInfo& spec = in->info();
  const int w = spec.width, h = spec.height, nc = spec.channels;
  const bool linear = is_float_type(spec.type);
  const size_t n = static_cast<size_t>(w) * h;
  out->width = w;
  out->height = h;
  out->rgb.assign(3 * n, 0);
  auto channel = [&](int c) { return nc >= 3 ? c : 0; };  // grey: replicated
  bool ok = false;
  std::string err;
  if (linear) {
    std::vector<float> px(n * nc);
    ok = in->read(nc, PixelType::kFloat, px.data(), &err);
    for (size_t i = 0; ok && i < n; ++i) {
      for (int c = 0; c < 3; ++c) out->rgb[3 * i + c] = linear_to_srgb8(px[i * nc + channel(c)]);
    }
  } else {
    std::vector<uint8_t> px(n * nc);
    ok = in->read(nc, PixelType::kUInt8, px.data(), &err);
    for (size_t i = 0; ok && i < n; ++i) {
      for (int c = 0; c < 3; ++c) out->rgb[3 * i + c] = px[i * nc + channel(c)];
    }
  }
  if (!ok) return Status::invalid_argument(path + ": cannot decode the image (" + err + ")");
  return Status::ok();
}

}  // namespace hv
