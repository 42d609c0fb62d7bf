// publish_output: fsync, rename, fsync the folder (render/output_file.h).
#include "render/output_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "store/env.h"

namespace hv {
namespace {

bool fsync_path(const std::string& path, int flags) {
  const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
  if (fd < 0) return false;
  const bool ok = ::fsync(fd) == 0;
  ::close(fd);
  return ok;
}

}  // namespace

Status publish_output(const std::string& tmp, const std::string& path) {
  if (!fsync_path(tmp, O_RDONLY)) {
    const std::string why = std::strerror(errno);
    std::remove(tmp.c_str());
    return Status::io_error(path + ": cannot make the finished file durable: " + why);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmp.c_str());
    return Status::io_error(path + ": cannot rename the finished file into place: " + why);
  }
  if (!fsync_path(dir_name(path), O_RDONLY | O_DIRECTORY)) {
    return Status::io_error(dir_name(path) + ": cannot fsync the output folder: " + std::strerror(errno));
  }
  return Status::ok();
}

}  // namespace hv
