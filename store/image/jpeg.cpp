// JPEG read with libjpeg-turbo (store/image/decoded_reader.h), with png.cpp's setjmp discipline.
#include <cstddef>
#include <cstdio>
// jpeglib.h uses FILE and size_t without including their headers: it comes after them.
#include <jpeglib.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <vector>

#include "store/base/one_line.h"
#include "store/image/decoded_reader.h"

namespace hv::image_direct {
namespace {

struct JpegState {
  jpeg_decompress_struct cinfo;
  jpeg_error_mgr jerr;
  jmp_buf jump;
  FILE* file = nullptr;
  bool created = false;
  char message[JMSG_LENGTH_MAX] = "";
  ~JpegState() {
    if (created) jpeg_destroy_decompress(&cinfo);
    if (file) std::fclose(file);
  }
};

void jpeg_error_fn(j_common_ptr c) {
  auto* st = reinterpret_cast<JpegState*>(c->client_data);
  (*c->err->format_message)(c, st->message);
  std::longjmp(st->jump, 1);
}
void jpeg_message_fn(j_common_ptr) {}

// 0: read; 1: an error (st->message); 2: left to the plugin.
int jpeg_header(JpegState* st) {
  st->cinfo.err = jpeg_std_error(&st->jerr);
  st->jerr.error_exit = jpeg_error_fn;
  st->jerr.output_message = jpeg_message_fn;
  st->cinfo.client_data = st;
  if (setjmp(st->jump)) return 1;
  jpeg_create_decompress(&st->cinfo);
  st->created = true;
  jpeg_stdio_src(&st->cinfo, st->file);
  jpeg_read_header(&st->cinfo, TRUE);
  // CMYK and YCCK (Adobe) files: OIIO converts them; they stay with it.
  if (st->cinfo.num_components != 1 && st->cinfo.num_components != 3) return 2;
  if (st->cinfo.jpeg_color_space == JCS_CMYK || st->cinfo.jpeg_color_space == JCS_YCCK) return 2;
  st->cinfo.out_color_space = st->cinfo.num_components == 1 ? JCS_GRAYSCALE : JCS_RGB;
  return 0;
}

bool jpeg_pixels(JpegState* st, uint8_t* out, size_t row_bytes) {
  if (setjmp(st->jump)) return false;
  jpeg_start_decompress(&st->cinfo);
  while (st->cinfo.output_scanline < st->cinfo.output_height) {
    JSAMPROW row = out + st->cinfo.output_scanline * row_bytes;
    jpeg_read_scanlines(&st->cinfo, &row, 1);
  }
  jpeg_finish_decompress(&st->cinfo);
  return true;
}

class JpegReader : public DecodedReader {
 public:
  JpegReader(std::unique_ptr<JpegState> st, ImageInfo info)
      : DecodedReader(std::move(info)), st_(std::move(st)) {}

 private:
  bool decode(Native* px, std::string* error) override {
    if (read_) return fail("JPEG: read once already", error);
    read_ = true;
    px->type = PixelType::kUInt8;
    px->u8.resize(static_cast<size_t>(info_.width) * info_.height * info_.channels);
    return jpeg_pixels(st_.get(), px->u8.data(),
                       static_cast<size_t>(info_.width) * info_.channels) ||
           fail(std::string("JPEG: ") + st_->message, error);
  }
  std::unique_ptr<JpegState> st_;
  bool read_ = false;
};

}  // namespace

std::unique_ptr<ImageReader> open_jpeg(const std::string& path, bool* handled, std::string* error) {
  auto st = std::make_unique<JpegState>();
  st->file = std::fopen(path.c_str(), "rb");
  if (!st->file) return nullptr;
  const int r = jpeg_header(st.get());
  if (r == 2) return nullptr;
  *handled = true;
  if (r == 1) {
    *error = std::string("JPEG: ") + st->message;
    return nullptr;
  }
  ImageInfo info;
  info.width = static_cast<int>(st->cinfo.image_width);
  info.height = static_cast<int>(st->cinfo.image_height);
  info.channels = st->cinfo.num_components;
  info.type = PixelType::kUInt8;
  info.type_name = "uint8";
  return std::make_unique<JpegReader>(std::move(st), info);
}

}  // namespace hv::image_direct
