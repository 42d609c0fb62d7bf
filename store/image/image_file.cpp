// Loading the image plugin on first use (store/image/image_file.h).
#include "store/image/image_file.h"

#include <mutex>

#include "store/base/plugin.h"
#include "store/image/image_direct.h"

namespace hv {

Status image_plugin(ImagePlugin** out) {
  static std::once_flag once;
  static ImagePlugin* plugin = nullptr;
  static Status status;
  std::call_once(once, [] {
    void* entry = nullptr;
    status = load_plugin_entry("hv_image_oiio.so", "hv_image_plugin_v2", &entry);
    if (status.is_ok()) plugin = reinterpret_cast<ImagePlugin* (*)()>(entry)();
  });
  *out = plugin;
  return status;
}

std::unique_ptr<ImageReader> open_image_reader(const std::string& path, std::string* error) {
  bool handled = false;
  std::unique_ptr<ImageReader> direct = open_direct_image(path, &handled, error);
  if (direct || handled) return direct;
  ImagePlugin* plugin = nullptr;
  const Status loaded = image_plugin(&plugin);
  if (!loaded.is_ok()) {
    *error = loaded.message();
    return nullptr;
  }
  return plugin->open(path, error);
}

Status open_image_file(const std::string& path, std::unique_ptr<ImageReader>* out) {
  std::string error;
  *out = open_image_reader(path, &error);
  if (!*out) return Status::invalid_argument(path + ": cannot decode the image (" + error + ")");
  return Status::ok();
}

Status write_image_file(const std::string& path, const ImageWriteSpec& spec, const void* data) {
  bool handled = false;
  std::string direct_error;
  if (write_direct_image(path, spec, data, &handled, &direct_error)) return Status::ok();
  if (handled) return Status::io_error(path + ": cannot write the image (" + direct_error + ")");
  ImagePlugin* plugin = nullptr;
  HV_RETURN_IF_ERROR(image_plugin(&plugin));
  std::string error;
  if (!plugin->write_file(path, spec, data, &error)) {
    return Status::io_error(path + ": cannot write the image (" + error + ")");
  }
  return Status::ok();
}

Status ocio_working_space(const std::string& config, const std::string& named,
                          ColourConfigInfo* info, std::string* working) {
  ImagePlugin* plugin = nullptr;
  HV_RETURN_IF_ERROR(image_plugin(&plugin));
  std::string err;
  if (!plugin->colour_config(config, info, &err)) {
    return Status::invalid_argument("ocio_config \"" + config + "\": " + err);
  }
  *working = named.empty() ? info->scene_linear : named;
  if (working->empty()) {
    return Status::invalid_argument(
        "the OpenColorIO config " + info->name +
        " has no scene_linear role; set 'ocio_working_space' to its name for linear "
        "light in Rec.709 primaries");
  }
  return Status::ok();
}

}  // namespace hv
