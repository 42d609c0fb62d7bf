// Finding and loading plugins (store/base/plugin.h).
#include "store/base/plugin.h"

#include <dlfcn.h>
#include <unistd.h>

#include <cstdlib>
#include <vector>

namespace hv {
namespace {

// The folder holding the running executable, or "" where /proc is not mounted.
std::string executable_dir() {
  std::string path(4096, '\0');
  const ssize_t n = readlink("/proc/self/exe", path.data(), path.size());
  if (n <= 0 || static_cast<size_t>(n) >= path.size()) return "";
  path.resize(static_cast<size_t>(n));
  const size_t slash = path.rfind('/');
  return slash == std::string::npos ? "" : path.substr(0, slash);
}

std::vector<std::string> plugin_dirs() {
  if (const char* env = std::getenv("HV_PLUGIN_DIR"); env && *env) {
    return {env};  // an explicit choice: no silent fallback to another build's plugins
  }
  std::vector<std::string> out;
  const std::string dir = executable_dir();
  if (!dir.empty()) {
    out.push_back(dir);
    out.push_back(dir + "/../lib/hv");
  }
#ifdef HV_PLUGIN_BUILD_DIR
  out.push_back(HV_PLUGIN_BUILD_DIR);
#endif
  return out;
}

}  // namespace

Status load_plugin_entry(const std::string& file, const std::string& entry, void** out) {
  *out = nullptr;
  std::string looked;
  for (const std::string& dir : plugin_dirs()) {
    const std::string path = dir + "/" + file;
    if (access(path.c_str(), F_OK) != 0) {
      looked += (looked.empty() ? "" : ", ") + dir;
      continue;
    }
    void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);  // never closed
    if (!handle) return Status::io_error("cannot load the plugin " + path + ": " + dlerror());
    *out = dlsym(handle, entry.c_str());
    if (!*out) {
      return Status::io_error("the plugin " + path + " has no " + entry +
                              " (a plugin of another hv version?)");
    }
    return Status::ok();
  }
  return Status::not_found("cannot find the plugin " + file + " (looked in " + looked +
                           "; set HV_PLUGIN_DIR to the folder holding it, or reinstall hv)");
}

}  // namespace hv
