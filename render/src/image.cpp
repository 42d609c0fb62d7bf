// Frame writers: OpenEXR directly (named channels, zip), PNG through the image plugin.
#include "render/image.h"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfChromaticities.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfRational.h>
#include <OpenEXR/ImfStandardAttributes.h>
#include <OpenEXR/ImfThreading.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <mutex>
#include <utility>

#include "render/output_file.h"
#include "store/image/image_file.h"

namespace hv {
namespace {

// An OpenEXR output stream into memory (the file is published whole afterwards).
class StringOStream : public Imf::OStream {
 public:
  explicit StringOStream(std::string* out) : Imf::OStream("memory"), out_(out) {}
  void write(const char c[], int n) override {
    if (pos_ + n > out_->size()) out_->resize(pos_ + n);
    std::memcpy(&(*out_)[pos_], c, static_cast<size_t>(n));
    pos_ += static_cast<uint64_t>(n);
  }
  uint64_t tellp() override { return pos_; }
  void seekp(uint64_t pos) override { pos_ = pos; }

 private:
  std::string* out_;
  uint64_t pos_ = 0;
};

// rgb (straight linear light in t's working space) through t's display transform.
Status display_rgb(const DisplayTransform& t, float* rgb, size_t pixels) {
  ColourConfigInfo info;
  std::string working;
  HV_RETURN_IF_ERROR(ocio_working_space(t.config, t.working, &info, &working));
  ImagePlugin* plugin = nullptr;
  HV_RETURN_IF_ERROR(image_plugin(&plugin));
  std::string err;
  if (plugin->display_colour(t.config, working, t.display, t.view, rgb, pixels, &err))
    return Status::ok();
  std::string displays;
  for (const std::string& d : info.displays) displays += (displays.empty() ? "" : ", ") + d;
  return Status::invalid_argument(
      err + "; the OpenColorIO config " + info.name +
      " has the displays: " + (displays.empty() ? "none" : displays) +
      (t.config.empty() && info.name == "built-in"
           ? " (OIIO's built-in set has none: name a config with ocio_config or $OCIO)"
           : ""));
}

}  // namespace

void Image::size_for_overwrite(int w, int h) {
  width = w;
  height = h;
  const size_t n = static_cast<size_t>(w) * h;
  rgba.resize(4 * n);
  z.resize(n);
  id.resize(n);
  shadow.clear();
  z_nearest.clear();
}

void Image::resize(int w, int h) {
  size_for_overwrite(w, h);
  std::fill(rgba.begin(), rgba.end(), 0.0f);
  std::fill(z.begin(), z.end(), 0.0f);
  std::fill(id.begin(), id.end(), 0u);
}

uint8_t Image::srgb8(size_t i, int c) const {
  const float a = rgba[4 * i + 3];
  return a > 0 ? linear_to_srgb8(rgba[4 * i + c] / a) : 0;
}

namespace {

// OpenEXR's global pool holds at least n threads (it is grown, never shrunk: writers on
// other threads may be using it).
void exr_pool_at_least(int n) {
  static std::mutex mu;
  std::lock_guard<std::mutex> l(mu);
  if (Imf::globalThreadCount() < n) Imf::setGlobalThreadCount(n);
}

}  // namespace

const std::vector<std::pair<std::string, ExrCompression>>& exr_compression_names() {
  static const std::vector<std::pair<std::string, ExrCompression>> kNames = {
      {"zip", ExrCompression::kZip},
      {"zips", ExrCompression::kZips},
      {"piz", ExrCompression::kPiz},
      {"rle", ExrCompression::kRle},
      {"none", ExrCompression::kNone}};
  return kNames;
}

bool exr_compression_named(const std::string& name, ExrCompression* out) {
  for (const auto& [n, c] : exr_compression_names()) {
    if (name == n) {
      *out = c;
      return true;
    }
  }
  return false;
}

void frame_rate_rational(double fps, int64_t* num, int64_t* den) {
  *num = 0;
  *den = 1;
  if (!(fps > 0) || !std::isfinite(fps)) return;
  const double ntsc = std::round(fps * 1.001);
  if (std::abs(fps - ntsc * 1000.0 / 1001.0) < 5e-4 && std::abs(fps - std::round(fps)) > 1e-6) {
    *num = static_cast<int64_t>(ntsc) * 1000;
    *den = 1001;
    return;
  }
  double best = 1e30;
  for (int64_t d = 1; d <= 1000; ++d) {
    const int64_t n = std::llround(fps * static_cast<double>(d));
    const double err = std::abs(static_cast<double>(n) / static_cast<double>(d) - fps);
    if (err < best - 1e-12) {
      best = err;
      *num = n;
      *den = d;
    }
    if (err < 1e-9) break;
  }
}

namespace {

// A column-vector 4x4 map as OpenEXR's row-vector M44f (p' = p M).
Imath::M44f exr_matrix(const Eigen::Matrix4d& m) {
  Imath::M44f out;
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) out[i][j] = static_cast<float>(m(j, i));
  }
  return out;
}

void add_camera_attributes(const Camera& cam, Imf::Header* header) {
  Eigen::Matrix4d Rt = Eigen::Matrix4d::Identity();
  Rt.topLeftCorner<3, 3>() = cam.R;
  Rt.topRightCorner<3, 1>() = cam.t;
  // hv's camera space is x right, y down, z forward (OpenCV); OpenEXR's is y up.
  Eigen::Matrix4d flip = Eigen::Matrix4d::Identity();
  flip(1, 1) = -1;
  Imf::addWorldToCamera(*header, exr_matrix(flip * Rt));
  // Pixel (column u, row r) covers [u - 0.5, u + 0.5] x [r - 0.5, r + 0.5]; NDC is
  // ((u + 0.5) / W, (r + 0.5) / H) after the divide by depth. Rows count from the top of
  // the written image; a bottom-left camera's v counts from its bottom.
  const Eigen::Matrix<double, 3, 4> P = cam.K * Rt.topRows<3>();
  Eigen::Matrix4d ndc = Eigen::Matrix4d::Zero();
  ndc.row(0) = (P.row(0) + 0.5 * P.row(2)) / cam.width;
  ndc.row(1) =
      cam.bottom_left_origin
          ? Eigen::Matrix<double, 1, 4>((cam.height - 0.5) * P.row(2) - P.row(1)) / cam.height
          : Eigen::Matrix<double, 1, 4>(P.row(1) + 0.5 * P.row(2)) / cam.height;
  ndc.row(2) = P.row(2);
  ndc.row(3) = P.row(2);
  Imf::addWorldToNDC(*header, exr_matrix(ndc));
}

}  // namespace

Status write_exr(const Image& img, const std::string& path, Env* env, int threads,
                 ExrCompression compression, const ExrMetadata& meta) {
  std::string bytes;
  if (threads > 1) exr_pool_at_least(threads);
  try {
    Imf::Header header(img.width, img.height);
    switch (compression) {
      case ExrCompression::kZip:
        header.compression() = Imf::ZIP_COMPRESSION;
        break;
      case ExrCompression::kZips:
        header.compression() = Imf::ZIPS_COMPRESSION;
        break;
      case ExrCompression::kPiz:
        header.compression() = Imf::PIZ_COMPRESSION;
        break;
      case ExrCompression::kRle:
        header.compression() = Imf::RLE_COMPRESSION;
        break;
      case ExrCompression::kNone:
        header.compression() = Imf::NO_COMPRESSION;
        break;
    }
    // Scene-linear light in Rec.709 / sRGB primaries, D65 white (OpenEXR's defaults,
    // written out so Nuke and OCIO-aware readers need not assume them).
    Imf::addChromaticities(header, Imf::Chromaticities());
    if (meta.camera) add_camera_attributes(*meta.camera, &header);
    if (meta.fps > 0) {
      int64_t n = 0, d = 1;
      frame_rate_rational(meta.fps, &n, &d);
      Imf::addFramesPerSecond(header, Imf::Rational(static_cast<int>(n), static_cast<unsigned>(d)));
    }
    for (const char* c : {"R", "G", "B", "A", "Z", "id"})
      header.channels().insert(c, Imf::Channel(Imf::FLOAT));
    if (!img.shadow.empty()) header.channels().insert("shadow", Imf::Channel(Imf::FLOAT));
    std::vector<float> ids(img.id.begin(), img.id.end());  // Nuke reads float id channels
    Imf::FrameBuffer fb;
    const size_t px = sizeof(float) * 4, row = px * img.width;
    char* base = const_cast<char*>(reinterpret_cast<const char*>(img.rgba.data()));
    fb.insert("R", Imf::Slice(Imf::FLOAT, base + 0, px, row));
    fb.insert("G", Imf::Slice(Imf::FLOAT, base + 4, px, row));
    fb.insert("B", Imf::Slice(Imf::FLOAT, base + 8, px, row));
    fb.insert("A", Imf::Slice(Imf::FLOAT, base + 12, px, row));
    // Z where nothing was drawn is +inf (far), as renderers write it: 0 would read as
    // nearest in a depth-of-field or depth merge.
    std::vector<float> z(img.z);
    for (float& v : z) {
      if (!(v > 0)) v = std::numeric_limits<float>::infinity();
    }
    fb.insert("Z", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(z.data()), sizeof(float),
                              sizeof(float) * img.width));
    fb.insert("id", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(ids.data()), sizeof(float),
                               sizeof(float) * img.width));
    if (!img.shadow.empty()) {
      fb.insert("shadow",
                Imf::Slice(Imf::FLOAT,
                           const_cast<char*>(reinterpret_cast<const char*>(img.shadow.data())),
                           sizeof(float), sizeof(float) * img.width));
    }
    StringOStream stream(&bytes);
    Imf::OutputFile file(stream, header, threads > 1 ? threads : 0);
    file.setFrameBuffer(fb);
    file.writePixels(img.height);
  } catch (const std::exception& e) {
    return Status::io_error(path + ": cannot encode EXR (" + e.what() + ")");
  }
  return publish_bytes(path, bytes, env);
}

Status check_display_transform(const DisplayTransform& t) {
  float grey[3] = {0.18f, 0.18f, 0.18f};
  return display_rgb(t, grey, 1);
}

Status write_png(const Image& img, const std::string& path, Env* env,
                 const DisplayTransform* display, PngCompression compression) {
  const size_t n = static_cast<size_t>(img.width) * img.height;
  std::vector<uint8_t> px(4 * n);
  auto level = [](float v) {
    return static_cast<uint8_t>(std::lround(std::fmin(std::fmax(v, 0.0f), 1.0f) * 255));
  };
  if (display && !display->display.empty()) {
    // Un-premultiplied in linear light first, as the sRGB path is, then the display's transform.
    std::vector<float> rgb(3 * n, 0.0f);
    for (size_t i = 0; i < n; ++i) {
      const float a = img.rgba[4 * i + 3];
      for (int c = 0; a > 0 && c < 3; ++c) rgb[3 * i + c] = img.rgba[4 * i + c] / a;
    }
    const Status s = display_rgb(*display, rgb.data(), n);
    if (!s.is_ok()) return Status::invalid_argument(path + ": " + s.message());
    for (size_t i = 0; i < n; ++i) {
      const bool empty = !(img.rgba[4 * i + 3] > 0);
      for (int c = 0; c < 3; ++c) px[4 * i + c] = empty ? 0 : level(rgb[3 * i + c]);
    }
  } else {
    for (size_t i = 0; i < n; ++i) {
      for (int c = 0; c < 3; ++c) px[4 * i + c] = img.srgb8(i, c);
    }
  }
  for (size_t i = 0; i < n; ++i) px[4 * i + 3] = level(img.rgba[4 * i + 3]);
  // px is straight alpha (un-premultiplied in linear light, then encoded), as PNG holds
  // it. Encoded by libpng directly (store/image/image_file.h), so a render job does not
  // load OpenImageIO; the sRGB chunk says what the colour is, unless a display transform
  // made it something else.
  const bool srgb = !display || display->display.empty();
  std::string bytes, error;
  if (!encode_png_rgba8(img.width, img.height, px.data(), srgb, compression, &bytes, &error)) {
    return Status::io_error(path + ": cannot encode PNG (" + error + ")");
  }
  return publish_bytes(path, bytes, env);
}

}  // namespace hv
