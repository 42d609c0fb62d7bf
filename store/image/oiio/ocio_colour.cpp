// OpenColorIO configurations and conversions through OIIO's ColorConfig; see
// store/image/oiio/ocio_colour.h. A configuration is read once a process and kept (OIIO says
// they are heavy to make); its processors are cached by OIIO.
#include "store/image/oiio/ocio_colour.h"

#include <OpenImageIO/color.h>
#include <OpenImageIO/strutil.h>

#include <algorithm>
#include <cstdlib>
#include <map>
#include <memory>
#include <mutex>

#include "store/base/one_line.h"

namespace hv {
namespace {

namespace OIIO = OIIO_NAMESPACE;

struct Loaded {
  std::unique_ptr<OIIO::ColorConfig> config;
  ColourConfigInfo info;
  std::string error;  // set when the file could not be read
};

// The configuration named `path`, read on first use.
const Loaded& load(const std::string& path) {
  static std::mutex mu;
  static std::map<std::string, std::unique_ptr<Loaded>> configs;
  std::lock_guard<std::mutex> lock(mu);
  std::unique_ptr<Loaded>& slot = configs[path];
  if (!slot) {
    slot = std::make_unique<Loaded>();
    slot->config = std::make_unique<OIIO::ColorConfig>(path);
    // OIIO falls back to its built-in set when a file cannot be read; that is only
    // right when no file was named, here or by $OCIO.
    const char* env = std::getenv("OCIO");
    const bool named = !path.empty() || (env && *env);
    if (named && (slot->config->has_error() || slot->config->configname() == "built-in")) {
      slot->error = "cannot read OpenColorIO config (" + one_line(slot->config->geterror()) + ")";
    } else {
      slot->info.name = slot->config->configname();
      slot->info.spaces = slot->config->getColorSpaceNames();
      // OIIO answers "linear" for a config without the role, whether it has such a
      // space or not.
      const char* def = slot->config->getDefaultDisplayName();
      if (def && *def) slot->info.displays.push_back(def);
      for (const std::string& d : slot->config->getDisplayNames()) {
        if (!def || d != def) slot->info.displays.push_back(d);
      }
      const char* lin = slot->config->getColorSpaceNameByRole("scene_linear");
      for (const std::string& name : slot->info.spaces) {
        if (lin && OIIO::Strutil::iequals(name, lin)) slot->info.scene_linear = name;
      }
    }
  }
  return *slot;
}

}  // namespace

bool ocio_config_info(const std::string& config, ColourConfigInfo* out, std::string* error) {
  const Loaded& c = load(config);
  if (!c.error.empty()) {
    *error = c.error;
    return false;
  }
  *out = c.info;
  return true;
}

namespace {

void apply(const OIIO::ColorProcessorHandle& p, float* rgb, size_t pixels) {
  // A row of at most 64k pixels at a time keeps the processor's sizes within int.
  constexpr size_t kRow = 1 << 16;
  for (size_t at = 0; at < pixels; at += kRow) {
    const int n = static_cast<int>(std::min(kRow, pixels - at));
    p->apply(rgb + 3 * at, n, 1, 3, sizeof(float), 3 * sizeof(float),
             static_cast<OIIO::stride_t>(n) * 3 * sizeof(float));
  }
}

}  // namespace

bool ocio_convert(const std::string& config, const std::string& from, const std::string& to,
                  float* rgb, size_t pixels, std::string* error) {
  const Loaded& c = load(config);
  if (!c.error.empty()) {
    *error = c.error;
    return false;
  }
  OIIO::ColorProcessorHandle p = c.config->createColorProcessor(from, to);
  if (!p) {
    *error = "no conversion from '" + from + "' to '" + to + "' (" +
             one_line(c.config->geterror()) + ")";
    return false;
  }
  apply(p, rgb, pixels);
  return true;
}

bool ocio_display(const std::string& config, const std::string& from, const std::string& display,
                  const std::string& view, float* rgb, size_t pixels, std::string* error) {
  const Loaded& c = load(config);
  if (!c.error.empty()) {
    *error = c.error;
    return false;
  }
  const char* def = view.empty() ? c.config->getDefaultViewName(display) : nullptr;
  const std::string v = view.empty() ? (def ? def : "") : view;
  OIIO::ColorProcessorHandle p = c.config->createDisplayTransform(display, v, from);
  if (!p) {
    *error = "no display transform from '" + from + "' to display '" + display + "', view '" + v +
             "' (" + one_line(c.config->geterror()) + ")";
    return false;
  }
  apply(p, rgb, pixels);
  return true;
}

}  // namespace hv
