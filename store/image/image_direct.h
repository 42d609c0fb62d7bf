#pragma once
// The capture formats of the hot paths decoded without the image plugin: PNG (8/16-bit
// grey or RGB, libpng), JPEG (grey or RGB, libjpeg-turbo) and EXR (one channel, RGB or
// RGBA, OpenEXR). Loading OpenImageIO costs a process about 0.3 s and 125 MiB
// (docs/PERFORMANCE.md, "Start-up"); an ingest of PNG/JPEG/EXR footage now never loads it.
// Each reader gives the pixels OIIO gives for the same file (tested bit for bit,
// tests/store/image_direct_test.cpp); any variant it does not read that way (alpha, a
// palette, CMYK, a data window, other channel sets) is left to the plugin.
// Rendered PNG frames (encode_png_rgba8, store/image/image_file.h) and the PNG and EXR files
// hv writes (synthetic footage) are encoded here too, so an ingest, a render job and
// `hv synth` never load OIIO. Thread-safety: a reader is used by one thread at a time; opening and
// encoding are thread-safe.
#include <memory>
#include <string>

#include "store/image/image_file.h"

namespace hv {

// A reader of path if it is a file this reads (by its first bytes), else null with
// *handled false (ask the plugin). Null with *handled true and a one-line *error: the
// file is this format but cannot be decoded.
std::unique_ptr<ImageReader> open_direct_image(const std::string& path, bool* handled,
                                               std::string* error);

// Writes path (.png: 8/16-bit, 1-4 channels, alpha only when marked straight; .exr: float
// or half, 1, 3 or 4 channels, zip) without the plugin; *handled false: not one of those,
// ask the plugin. False with *handled true and a one-line *error: it could not be written.
bool write_direct_image(const std::string& path, const ImageWriteSpec& spec, const void* data,
                        bool* handled, std::string* error);

}  // namespace hv
