#pragma once
// A rendered frame: premultiplied linear RGBA, camera depth Z (0 where nothing was hit)
// and the object id (label) of the nearest surface. Writers: EXR with the channels Nuke
// expects (R, G, B, A, Z, id, and shadow when a light is set), PNG (straight sRGB RGBA, 8-bit).
// Plain value.

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "store/base/status.h"
#include "store/image/image_file.h"  // PngCompression
#include "store/model/camera.h"
#include "store/model/colour.h"  // srgb_to_linear, linear_to_srgb8

namespace hv {

class Env;

struct Image {
  int width = 0, height = 0;
  std::vector<float> rgba;       // 4 per pixel, linear, premultiplied by alpha
  std::vector<float> z;          // camera-space depth of the front surface; 0 = empty
  std::vector<uint32_t> id;      // label of the front surface; 0 = empty
  std::vector<float> shadow;     // empty: no light; else how much shadow darkened each pixel (0..1)
  std::vector<float> z_nearest;  // empty unless asked for: the nearest splat core's depth (else any
                                 // splat's; 0: none)
  void resize(int w, int h);     // every pixel empty: colour, depth and id zero
  // Sized for a writer that sets every pixel's colour, depth and id (the splatter's
  // resolve): their values are left as they were, not cleared. shadow and z_nearest empty.
  void size_for_overwrite(int w, int h);
  // 8-bit straight (un-premultiplied) sRGB of pixel i, channel c (0..2).
  uint8_t srgb8(size_t i, int c) const;
};

// An OpenColorIO display transform for the 8-bit frames (render.splat's display keys):
// straight linear colour, from the config's working space to `display` through `view`.
struct DisplayTransform {
  std::string config;   // an .ocio file; "" = the one $OCIO names, else OIIO's built-in set
  std::string working;  // the config's linear Rec.709 space; "" = its scene_linear role
  std::string display;  // "" = none: the sRGB curve
  std::string view;     // "" = the display's default view
};

// OK if `t` names a config, working space, display and view that exist; else the message
// says which is missing and lists the config's displays.
Status check_display_transform(const DisplayTransform& t);

// Atomic writes (temp file + rename): a killed job never leaves a torn frame.
// env: where the finished file is published (null: the POSIX Env).
// An EXR's lossless compression, as Nuke's Write node names them: zip (16 scanlines a
// block, the default), zips (one), piz (wavelet), rle, none.
enum class ExrCompression { kZip, kZips, kPiz, kRle, kNone };
// Their names, in that order ("zip", "zips", "piz", "rle", "none").
const std::vector<std::pair<std::string, ExrCompression>>& exr_compression_names();
// The compression of that name; false for any other name.
bool exr_compression_named(const std::string& name, ExrCompression* out);
// How a render's frame files are compressed (render.splat's exr_compression and
// png_compression; the defaults of write_exr and write_png).
struct FrameCompression {
  ExrCompression exr = ExrCompression::kZip;
  PngCompression png = PngCompression::kFast;
};
// threads > 1 compresses that many blocks of scanlines at once (OpenEXR's thread pool,
// grown to it on first use); the file's bytes are the same at any count.
// What an EXR's header says of its render, with OpenEXR's standard attributes, so a
// compositor can line 3D elements up with it: `camera` (null: none) as worldToCamera
// (x right, y up, z into the view) and worldToNDC ((0, 0) the display window's top-left
// corner, (1, 1) its bottom-right), `fps` (0: none) as framesPerSecond (24000/1001 and the
// other NTSC rates exactly).
struct ExrMetadata {
  const Camera* camera = nullptr;
  double fps = 0;
};
Status write_exr(const Image& image, const std::string& path, Env* env = nullptr, int threads = 1,
                 ExrCompression compression = FrameCompression{}.exr, const ExrMetadata& meta = {});
// A frame rate as a rational: N * 1000 / 1001 exactly for the NTSC rates (23.976, 29.97,
// 59.94 ...), else the nearest fraction with a denominator up to 1000.
void frame_rate_rational(double fps, int64_t* num, int64_t* den);
// display: null or no display, the sRGB curve; else that transform.
Status write_png(const Image& image, const std::string& path, Env* env = nullptr,
                 const DisplayTransform* display = nullptr,
                 PngCompression compression = FrameCompression{}.png);

}  // namespace hv
