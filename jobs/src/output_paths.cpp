// What a job writes outside its store (jobs/src/output_paths.h).
#include "jobs/src/output_paths.h"

#include <filesystem>

namespace hv {
namespace {

namespace fs = std::filesystem;

// Absolute and normal, with the symbolic links of its existing part resolved.
std::string resolve(const std::string& path) {
  std::error_code ec;
  fs::path p = fs::weakly_canonical(fs::absolute(path, ec), ec);
  if (ec) p = fs::absolute(path, ec).lexically_normal();
  std::string s = p.string();
  while (s.size() > 1 && s.back() == '/') s.pop_back();
  return s;
}

bool under(const std::string& path, const std::string& dir) {
  if (path == dir) return true;
  if (dir == "/") return true;
  return path.size() > dir.size() && path.compare(0, dir.size(), dir) == 0 &&
         path[dir.size()] == '/';
}

// A path in a message: at most 200 characters, so a huge name gives a short line.
std::string shown(const std::string& path) {
  return path.size() <= 200 ? path : path.substr(0, 200) + "...";
}

}  // namespace

OutputPaths::OutputPaths(const std::vector<std::string>& stores) {
  for (const std::string& s : stores) {
    if (!s.empty()) stores_.emplace_back(resolve(s), s);
  }
}

std::string OutputPaths::resolved(const std::string& path) {
  // Outputs of one step differ in their file names: resolve each folder once.
  const fs::path p(path);
  const std::string parent = p.parent_path().string();
  auto it = parents_.find(parent);
  if (it == parents_.end())
    it = parents_.emplace(parent, resolve(parent.empty() ? "." : parent)).first;
  const std::string name = p.filename().string();
  if (name.empty() || name == "." || name == "..") return resolve(path);
  return it->second == "/" ? "/" + name : it->second + "/" + name;
}

Status OutputPaths::claim(const OutputClaim& c) {
  if (c.path.empty()) return Status::ok();
  if (c.path.size() > 4096) {
    return Status::invalid_argument(c.who + ": the path is " + std::to_string(c.path.size()) +
                                    " bytes long (at most 4096): " + shown(c.path));
  }
  const std::string r = resolved(c.path);
  for (const auto& [dir, given] : stores_) {
    if (under(r, dir)) {
      return Status::invalid_argument(
          c.who + ": " + shown(c.path) + " lies inside the store " + given +
          " (an output there could replace the store's own files); write it elsewhere");
    }
  }
  const auto [it, fresh] = claims_.emplace(r, c.who);
  if (!fresh) {
    return Status::invalid_argument(c.who + ": " + shown(c.path) + " is also written by " +
                                    it->second + "; give each its own name");
  }
  return Status::ok();
}

}  // namespace hv
