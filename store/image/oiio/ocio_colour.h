#pragma once
// OpenColorIO through OpenImageIO's ColorConfig, for the image plugin
// (store/image/image_file.h: colour_config, convert_colour, display_colour).
// Thread-safety: both functions may be called from any thread.
#include <string>

#include "store/image/image_file.h"

namespace hv {

bool ocio_config_info(const std::string& config, ColourConfigInfo* out, std::string* error);
bool ocio_convert(const std::string& config, const std::string& from, const std::string& to,
                  float* rgb, size_t pixels, std::string* error);
bool ocio_display(const std::string& config, const std::string& from, const std::string& display,
                  const std::string& view, float* rgb, size_t pixels, std::string* error);

}  // namespace hv
