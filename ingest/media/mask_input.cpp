// Reading a matte painted in a capture camera (ingest/media/mask_input.h).
#include "ingest/media/mask_input.h"

#include <filesystem>
#include <memory>

#include "ingest/capture.h"  // expand_frame_pattern
#include "store/image/image_file.h"

namespace hv {
namespace {

Status open_mask(const std::string& path, const Camera& camera, std::unique_ptr<ImageReader>* out) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    return Status::not_found(path + ": no such mask image");
  HV_RETURN_IF_ERROR(open_image_file(path, out));
  const ImageInfo& info = (*out)->info();
  if (info.width != camera.width || info.height != camera.height) {
    return Status::invalid_argument(path + ": the mask is " + std::to_string(info.width) + "x" +
                                    std::to_string(info.height) + ", camera " + camera.name +
                                    " is " + std::to_string(camera.width) + "x" +
                                    std::to_string(camera.height));
  }
  if (info.channels < 1) return Status::invalid_argument(path + ": the mask has no channels");
  return Status::ok();
}

}  // namespace

Status check_masks(const std::string& pattern, int first, int last, const Camera& camera) {
  for (int f = first; f <= last; ++f) {
    std::unique_ptr<ImageReader> r;
    HV_RETURN_IF_ERROR(open_mask(expand_frame_pattern(pattern, f), camera, &r));
  }
  return Status::ok();
}

Status load_masks(const std::string& pattern, int first, int last, const Camera& camera,
                  double threshold, std::vector<std::vector<uint64_t>>* out) {
  out->clear();
  for (int f = first; f <= last; ++f) {
    const std::string path = expand_frame_pattern(pattern, f);
    std::unique_ptr<ImageReader> r;
    HV_RETURN_IF_ERROR(open_mask(path, camera, &r));
    const int channels = r->info().channels;
    std::vector<float> px(static_cast<size_t>(camera.width) * camera.height * channels);
    std::string error;
    if (!r->read(channels, PixelType::kFloat, px.data(), &error))
      return Status::invalid_argument(path + ": " + error);
    // The matte: alpha where the image has one (grey + alpha, RGBA), else the first channel.
    const int c = channels == 2 || channels == 4 ? channels - 1 : 0;
    const size_t n = static_cast<size_t>(camera.width) * camera.height;
    std::vector<uint64_t> mask((n + 63) / 64, 0);
    for (size_t i = 0; i < n; ++i) {
      if (px[i * channels + c] >= threshold) mask[i / 64] |= uint64_t{1} << (i % 64);
    }
    out->push_back(std::move(mask));
  }
  return Status::ok();
}

}  // namespace hv
