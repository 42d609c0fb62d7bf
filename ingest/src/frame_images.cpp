// Decoding of capture images (through the image plugin), with errors that name the file.
#include "ingest/frame_images.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "store/image/image_file.h"
#include "store/model/colour.h"

namespace hv {
namespace {

Status open_image(const std::string& path, std::unique_ptr<ImageReader>* in) {
  std::string err;
  *in = open_image_reader(path, &err);
  if (!*in) {
    FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) return Status::not_found(path + ": frame file is missing");
    std::fclose(f);
    return Status::invalid_argument(path + ": cannot decode image (" + err + ")");
  }
  return Status::ok();
}

Status check_size(const std::string& path, const ImageInfo& spec, const Camera& cam) {
  if (spec.width != cam.width || spec.height != cam.height) {
    return Status::invalid_argument(path + ": image is " + std::to_string(spec.width) + "x" +
                                    std::to_string(spec.height) + ", camera '" + cam.name +
                                    "' is calibrated for " + std::to_string(cam.width) + "x" +
                                    std::to_string(cam.height));
  }
  return Status::ok();
}

Status check_depth_format(const std::string& path, const ImageInfo& spec,
                          const DepthEncoding& enc) {
  const PixelType f = spec.type;
  switch (enc.kind) {
    case DepthEncoding::Kind::kExrMetres:
      if (f != PixelType::kFloat && f != PixelType::kHalf) {
        return Status::invalid_argument(path +
                                        ": depth encoding exr-metres needs a float or half "
                                        "image, this one is " +
                                        spec.type_name);
      }
      break;
    case DepthEncoding::Kind::kPng16:
      if (f != PixelType::kUInt16) {
        return Status::invalid_argument(path +
                                        ": depth encoding png16 needs a 16-bit image, this "
                                        "one is " +
                                        spec.type_name + " (wrong bit depth)");
      }
      break;
    case DepthEncoding::Kind::kMsrInverse8:
      if (f != PixelType::kUInt8) {
        return Status::invalid_argument(path +
                                        ": depth encoding msr-inverse8 needs an 8-bit image, "
                                        "this one is " +
                                        spec.type_name + " (wrong bit depth)");
      }
      break;
  }
  return Status::ok();
}

Status read_pixels(ImageReader& in, const std::string& path, int nchannels, PixelType type,
                   void* data) {
  std::string err;
  if (!in.read(nchannels, type, data, &err)) {
    return Status::invalid_argument(path + ": image is truncated or corrupt (" + err + ")");
  }
  return Status::ok();
}

// `pixels` RGB triples from camera cc's OpenColorIO colour space to the working space;
// an unknown space is named with the manifest's line and the config's spaces.
Status ocio_to_linear(const Capture& capture, const CaptureCamera& cc, float* rgb, size_t pixels) {
  ImagePlugin* plugin = nullptr;
  HV_RETURN_IF_ERROR(image_plugin(&plugin));
  ColourConfigInfo info;
  std::string working, err;
  const Status ws =
      ocio_working_space(capture.ocio_config_file(), capture.ocio_working_space, &info, &working);
  if (!ws.is_ok()) {
    return Status::invalid_argument(
        (capture.ocio_config_at.empty() ? capture.path : capture.ocio_config_at) + ": " +
        ws.message());
  }
  if (plugin->convert_colour(capture.ocio_config_file(), cc.ocio_space, working, rgb, pixels, &err))
    return Status::ok();
  std::string spaces;
  for (size_t i = 0; i < info.spaces.size() && i < 24; ++i)
    spaces += (i ? ", " : "") + info.spaces[i];
  if (info.spaces.size() > 24) spaces += ", ...";
  return Status::invalid_argument((cc.colour_space_at.empty() ? capture.path : cc.colour_space_at) +
                                  ": camera '" + cc.camera.name + "' colour_space \"" +
                                  cc.ocio_space + "\": " + err + "; the OpenColorIO config " +
                                  info.name + " has: " + spaces +
                                  " (or use \"auto\", \"srgb\", \"linear\")");
}

}  // namespace

Status load_camera_frame(const Capture& capture, int cam_index, int frame, FrameImages* out) {
  const CaptureCamera& cc = capture.cameras[cam_index];
  const Camera& cam = cc.camera;
  const size_t n = static_cast<size_t>(cam.width) * cam.height;
  out->width = cam.width;
  out->height = cam.height;

  // Colour: any bit depth, to the samples' 8-bit sRGB; grey images are replicated to RGB.
  // Linear light (float and half files, or colour_space = "linear") is encoded with the
  // sRGB curve; sRGB-encoded files are only requantised.
  const std::string cpath = capture.resolve(cc.colour, frame);
  std::unique_ptr<ImageReader> in;
  HV_RETURN_IF_ERROR(open_image(cpath, &in));
  HV_RETURN_IF_ERROR(check_size(cpath, in->info(), cam));
  const int cch = in->info().channels >= 3 ? 3 : 1;
  const bool is_float = is_float_type(in->info().type);
  const bool linear = cc.colour_space == ColourSpace::kLinear ||
                      (cc.colour_space == ColourSpace::kAuto && is_float);
  // A colour balance is applied to the file's own precision (apply_colour_balance), not
  // to its 8-bit quantisation.
  const bool keep_linear = cc.has_colour_balance();
  out->rgb.resize(n * 3);
  out->linear.clear();
  const bool ocio = cc.colour_space == ColourSpace::kOcio;
  if (ocio || linear || (keep_linear && in->info().type != PixelType::kUInt8)) {
    // As floats (an integer file's levels over its range), grey replicated to RGB. Linear
    // light (through OpenColorIO first for a named space) is encoded with the sRGB curve;
    // sRGB-encoded values of more than 8 bits kept for a balance are decoded beside their
    // 8-bit levels (which the balance replaces).
    std::vector<float> px(n * cch), rgb(3 * n);
    HV_RETURN_IF_ERROR(read_pixels(*in, cpath, cch, PixelType::kFloat, px.data()));
    for (size_t i = 0; i < 3 * n; ++i) rgb[i] = px[cch == 3 ? i : i / 3];
    if (ocio) HV_RETURN_IF_ERROR(ocio_to_linear(capture, cc, rgb.data(), n));
    for (size_t i = 0; i < 3 * n; ++i) {
      if (ocio || linear) {
        out->rgb[i] = linear_to_srgb8(rgb[i]);
      } else {
        const float v = std::fmin(std::fmax(rgb[i], 0.0f), 1.0f);
        out->rgb[i] = static_cast<uint8_t>(v * 255 + 0.5f);
        rgb[i] = srgb_decode(v);
      }
    }
    if (keep_linear) out->linear = std::move(rgb);
  } else if (cch == 3) {
    HV_RETURN_IF_ERROR(read_pixels(*in, cpath, 3, PixelType::kUInt8, out->rgb.data()));
  } else {
    std::vector<uint8_t> grey(n);
    HV_RETURN_IF_ERROR(read_pixels(*in, cpath, 1, PixelType::kUInt8, grey.data()));
    for (size_t i = 0; i < n; ++i)
      out->rgb[3 * i] = out->rgb[3 * i + 1] = out->rgb[3 * i + 2] = grey[i];
  }
  in.reset();

  // Depth: one channel (the first), decoded per the encoding into scene units.
  const std::string dpath = capture.resolve(cc.depth, frame);
  HV_RETURN_IF_ERROR(open_image(dpath, &in));
  HV_RETURN_IF_ERROR(check_size(dpath, in->info(), cam));
  HV_RETURN_IF_ERROR(check_depth_format(dpath, in->info(), cc.encoding));
  out->depth.resize(n);
  const DepthEncoding& enc = cc.encoding;
  const double upm = capture.units_per_metre;
  if (enc.kind == DepthEncoding::Kind::kExrMetres) {
    HV_RETURN_IF_ERROR(read_pixels(*in, dpath, 1, PixelType::kFloat, out->depth.data()));
    for (size_t i = 0; i < n; ++i) {
      const float d = out->depth[i];
      if (!std::isfinite(d) || d < 0) {
        return Status::invalid_argument(
            dpath + ": depth at pixel (" + std::to_string(i % cam.width) + ", " +
            std::to_string(i / cam.width) + ") is " + std::to_string(d) +
            "; depth must be finite and >= 0 "
            "(0 marks a hole)");
      }
      out->depth[i] = static_cast<float>(d * upm);
    }
  } else if (enc.kind == DepthEncoding::Kind::kPng16) {
    std::vector<uint16_t> raw(n);
    HV_RETURN_IF_ERROR(read_pixels(*in, dpath, 1, PixelType::kUInt16, raw.data()));
    for (size_t i = 0; i < n; ++i) out->depth[i] = static_cast<float>(raw[i] / enc.scale * upm);
  } else {
    std::vector<uint8_t> raw(n);
    HV_RETURN_IF_ERROR(read_pixels(*in, dpath, 1, PixelType::kUInt8, raw.data()));
    // MSR DepthLevelToZ: Z = 1 / ((d/255)(1/MinZ - 1/MaxZ) + 1/MaxZ), already scene units.
    const double a = 1.0 / enc.min_z - 1.0 / enc.max_z, b = 1.0 / enc.max_z;
    for (size_t i = 0; i < n; ++i)
      out->depth[i] = static_cast<float>(1.0 / (raw[i] / 255.0 * a + b));
  }
  in.reset();

  out->ids.clear();
  if (!cc.ids.empty()) {
    const std::string ipath = capture.resolve(cc.ids, frame);
    HV_RETURN_IF_ERROR(open_image(ipath, &in));
    HV_RETURN_IF_ERROR(check_size(ipath, in->info(), cam));
    out->ids.resize(n);
    HV_RETURN_IF_ERROR(read_pixels(*in, ipath, 1, PixelType::kUInt32, out->ids.data()));
    // OIIO normalises integer images to the full range of the requested type; undo it.
    const PixelType f = in->info().type;
    const uint32_t div = f == PixelType::kUInt8    ? 0x01010101u
                         : f == PixelType::kUInt16 ? 0x00010001u
                                                   : 1u;
    for (uint32_t& v : out->ids) v /= div;
    in.reset();
  }
  return Status::ok();
}

Status check_capture_files(const Capture& capture, int first_frame, int last_frame) {
  for (int f = first_frame; f <= last_frame; ++f) {
    for (size_t c = 0; c < capture.cameras.size(); ++c) {
      const CaptureCamera& cc = capture.cameras[c];
      if (cc.colour_space == ColourSpace::kOcio) {
        float grey[3] = {0.18f, 0.18f, 0.18f};
        HV_RETURN_IF_ERROR(ocio_to_linear(capture, cc, grey, 1));
      }
      std::unique_ptr<ImageReader> in;
      const std::string cpath = capture.resolve(cc.colour, f);
      HV_RETURN_IF_ERROR(open_image(cpath, &in));
      HV_RETURN_IF_ERROR(check_size(cpath, in->info(), cc.camera));
      const std::string dpath = capture.resolve(cc.depth, f);
      HV_RETURN_IF_ERROR(open_image(dpath, &in));
      HV_RETURN_IF_ERROR(check_size(dpath, in->info(), cc.camera));
      HV_RETURN_IF_ERROR(check_depth_format(dpath, in->info(), cc.encoding));
      if (!cc.ids.empty()) {
        const std::string ipath = capture.resolve(cc.ids, f);
        HV_RETURN_IF_ERROR(open_image(ipath, &in));
        HV_RETURN_IF_ERROR(check_size(ipath, in->info(), cc.camera));
      }
    }
  }
  return Status::ok();
}

}  // namespace hv
