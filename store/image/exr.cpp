// EXR read and written with OpenEXR (store/image/decoded_reader.h): one channel, or R, G,
// B (and A) in that order, as OIIO orders them; the data window must be the display window.
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfOutputFile.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "store/base/one_line.h"
#include "store/image/decoded_reader.h"

namespace hv::image_direct {
namespace {

class ExrReader : public DecodedReader {
 public:
  ExrReader(std::unique_ptr<Imf::InputFile> file, std::vector<std::string> names, ImageInfo info)
      : DecodedReader(std::move(info)), file_(std::move(file)), names_(std::move(names)) {}

 private:
  bool decode(Native* px, std::string* error) override {
    px->type = PixelType::kFloat;
    const size_t n = static_cast<size_t>(info_.width) * info_.height, ch = names_.size();
    px->f32.assign(n * ch, 0.0f);
    try {
      Imf::FrameBuffer fb;
      for (size_t c = 0; c < ch; ++c) {
        fb.insert(names_[c], Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(px->f32.data() + c),
                                        sizeof(float) * ch, sizeof(float) * ch * info_.width));
      }
      file_->setFrameBuffer(fb);
      file_->readPixels(0, info_.height - 1);
    } catch (const std::exception& e) {
      return fail(one_line(std::string("EXR: ") + e.what()), error);
    }
    return true;
  }
  std::unique_ptr<Imf::InputFile> file_;
  std::vector<std::string> names_;
};

// OpenEXR reads a file's whole chunk offset table (8 bytes a chunk) when it opens it, so a
// damaged header claiming a vast data window would have it allocate gigabytes. The table
// is stored in the file: a file shorter than it is damaged, whatever its header says. The
// header is walked here (name, type, size, value per attribute) for the data window, the
// compression (lines a chunk) and the tile size. False with *error when the file cannot
// hold its table; true when it can, or when the header cannot be walked (OpenEXR then
// reports it). *deep and *multipart: the version field's flags (a multi-part file's
// headers are not walked).
bool exr_offsets_fit(const std::string& path, bool* deep, bool* multipart, std::string* error) {
  FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return true;
  std::vector<unsigned char> head(1 << 16);
  const size_t got = std::fread(head.data(), 1, head.size(), f);
  std::fseek(f, 0, SEEK_END);
  const long size = std::ftell(f);
  std::fclose(f);
  auto i32 = [&](size_t at) {
    return static_cast<int32_t>(head[at] | head[at + 1] << 8 | head[at + 2] << 16 |
                                static_cast<uint32_t>(head[at + 3]) << 24);
  };
  if (got < 8) return true;
  *deep = i32(4) & 0x800, *multipart = i32(4) & 0x1000;
  if (*multipart) return true;
  size_t at = 8;
  int64_t ymin = 0, ymax = -1, xmin = 0, xmax = -1, tile_x = 0, tile_y = 0;
  int lines = 1;
  bool ended = false;
  while (at < got) {
    if (head[at] == 0) {
      ended = true;
      ++at;
      break;
    }
    const size_t name_end = std::find(head.begin() + at, head.begin() + got, 0) - head.begin();
    const size_t type_end =
        name_end + 1 < got
            ? std::find(head.begin() + name_end + 1, head.begin() + got, 0) - head.begin()
            : got;
    if (type_end + 5 > got) return true;
    const std::string name(head.begin() + at, head.begin() + name_end);
    const int32_t n = i32(type_end + 1);
    const size_t value = type_end + 5;
    if (n < 0 || value + n > got) return true;
    if (name == "dataWindow" && n == 16)
      xmin = i32(value), ymin = i32(value + 4), xmax = i32(value + 8), ymax = i32(value + 12);
    if (name == "compression" && n == 1) {
      static const int kLines[10] = {
          1,  1,  1,  16, 32,
          16, 32, 32, 32, 256};  // NO, RLE, ZIPS, ZIP, PIZ, PXR24, B44, B44A, DWAA, DWAB
      lines = head[value] < 10 ? kLines[head[value]] : 1;
    }
    if (name == "tiles" && n >= 8)
      tile_x = static_cast<uint32_t>(i32(value)), tile_y = static_cast<uint32_t>(i32(value + 4));
    at = value + static_cast<size_t>(n);
  }
  if (!ended || ymax < ymin || xmax < xmin) return true;
  const int64_t h = ymax - ymin + 1, w = xmax - xmin + 1;
  const int64_t chunks = tile_x > 0 && tile_y > 0
                             ? ((w + tile_x - 1) / tile_x) * ((h + tile_y - 1) / tile_y)
                             : (h + lines - 1) / lines;
  if (static_cast<int64_t>(at) + 8 * chunks <= size) return true;
  *error = "EXR: the file (" + std::to_string(size) +
           " bytes) is shorter than the offset table of its " + std::to_string(w) + "x" +
           std::to_string(h) + " data window: damaged or truncated";
  return false;
}

}  // namespace

std::unique_ptr<ImageReader> open_exr(const std::string& path, bool* handled, std::string* error) {
  bool deep = false, multipart = false;  // open_direct_image checked the magic number
  if (!exr_offsets_fit(path, &deep, &multipart,
                       error)) {  // before OpenEXR (or OIIO, for a deep file) allocates it
    *handled = true;
    return nullptr;
  }
  if (deep || multipart) return nullptr;
  std::unique_ptr<Imf::InputFile> file;
  try {
    file = std::make_unique<Imf::InputFile>(path.c_str(), 1);
  } catch (const std::exception&) {
    return nullptr;  // the plugin reports a damaged header in its own words
  }
  const Imf::Header& h = file->header();
  if (h.dataWindow() != h.displayWindow() || h.dataWindow().min.x != 0 || h.dataWindow().min.y != 0)
    return nullptr;
  std::vector<std::string> names;
  Imf::PixelType type = Imf::FLOAT;
  bool mixed = false;
  for (auto it = h.channels().begin(); it != h.channels().end(); ++it) {
    if (!names.empty() && it.channel().type != type) mixed = true;
    type = it.channel().type;
    names.push_back(it.name());
    if (it.channel().xSampling != 1 || it.channel().ySampling != 1) return nullptr;
  }
  const bool rgb = names == std::vector<std::string>{"B", "G", "R"},
             rgba = names == std::vector<std::string>{"A", "B", "G", "R"};
  if (mixed || type == Imf::UINT || !(names.size() == 1 || rgb || rgba)) return nullptr;
  if (rgb) names = {"R", "G", "B"};
  if (rgba) names = {"R", "G", "B", "A"};
  *handled = true;
  (void)error;
  ImageInfo info;
  info.width = h.dataWindow().max.x + 1;
  info.height = h.dataWindow().max.y + 1;
  info.channels = static_cast<int>(names.size());
  info.type = type == Imf::HALF ? PixelType::kHalf : PixelType::kFloat;
  info.type_name = type == Imf::HALF ? "half" : "float";
  return std::make_unique<ExrReader>(std::move(file), std::move(names), info);
}

bool write_exr_file(const std::string& path, const ImageWriteSpec& w, const void* data,
                    std::string* error) {
  std::vector<std::string> names = w.channel_names;
  if (names.empty()) {
    names = w.channels == 1 ? std::vector<std::string>{"Y"}
                            : std::vector<std::string>{"R", "G", "B", "A"};
    names.resize(static_cast<size_t>(w.channels));
  }
  if (static_cast<int>(names.size()) != w.channels)
    return fail("EXR: channel names do not match the channels", error);
  try {
    Imf::Header header(w.width, w.height);
    header.compression() = Imf::ZIP_COMPRESSION;
    const Imf::PixelType type = w.type == PixelType::kFloat ? Imf::FLOAT : Imf::HALF;
    const size_t size = w.type == PixelType::kFloat ? 4 : 2,
                 px = size * static_cast<size_t>(w.channels);
    Imf::FrameBuffer fb;
    for (int c = 0; c < w.channels; ++c) {
      header.channels().insert(names[c], Imf::Channel(type));
      char* base = const_cast<char*>(static_cast<const char*>(data)) + c * size;
      fb.insert(names[c], Imf::Slice(type, base, px, px * w.width));
    }
    Imf::OutputFile file(path.c_str(), header, 1);
    file.setFrameBuffer(fb);
    file.writePixels(w.height);
  } catch (const std::exception& e) {
    return fail(one_line(std::string("EXR: ") + e.what()), error);
  }
  return true;
}

}  // namespace hv::image_direct
