// The POSIX Env: plain open/pread/write/fsync/rename/flock.
#include <dirent.h>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "store/env.h"

namespace hv {
namespace {

Status posix_error(const std::string& what, const std::string& path, int err) {
  std::string msg = path + ": " + what + ": " + std::strerror(err);
  if (err == ENOENT) return Status::not_found(msg);
  return Status::io_error(msg);
}

// Opens path with flags and fsyncs it; errors say "open<kind>" / "fsync<kind>".
Status fsync_path(const std::string& path, int flags, const char* kind) {
  const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
  if (fd < 0) return posix_error(std::string("open") + kind, path, errno);
  const int r = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (r != 0) return posix_error(std::string("fsync") + kind, path, err);
  return Status::ok();
}

class PosixWritableFile : public WritableFile {
 public:
  PosixWritableFile(std::string path, int fd) : path_(std::move(path)), fd_(fd) {}
  ~PosixWritableFile() override { close().ignore_error(); }
  Status append(std::string_view data) override {
    const char* p = data.data();
    size_t left = data.size();
    while (left > 0) {
      ssize_t n = ::write(fd_, p, left);
      if (n < 0) {
        if (errno == EINTR) continue;
        return posix_error("write", path_, errno);
      }
      p += n;
      left -= static_cast<size_t>(n);
    }
    return Status::ok();
  }
  Status sync() override {
    if (::fdatasync(fd_) != 0) return posix_error("fsync", path_, errno);
    return Status::ok();
  }
  Status close() override {
    if (fd_ >= 0) {
      int r = ::close(fd_);
      fd_ = -1;
      if (r != 0) return posix_error("close", path_, errno);
    }
    return Status::ok();
  }

 private:
  std::string path_;
  int fd_;
};

class PosixRandomAccessFile : public RandomAccessFile {
 public:
  PosixRandomAccessFile(std::string path, int fd) : path_(std::move(path)), fd_(fd) {}
  ~PosixRandomAccessFile() override { ::close(fd_); }
  Status read(uint64_t offset, size_t n, std::string* out) const override {
    out->resize(n);
    size_t done = 0;
    while (done < n) {
      ssize_t r = ::pread(fd_, out->data() + done, n - done, static_cast<off_t>(offset + done));
      if (r < 0) {
        if (errno == EINTR) continue;
        return posix_error("read", path_, errno);
      }
      if (r == 0) {
        return Status::io_error(path_ + ": truncated read at offset " +
                                std::to_string(offset + done));
      }
      done += static_cast<size_t>(r);
    }
    return Status::ok();
  }

 private:
  std::string path_;
  int fd_;
};

class PosixFileLock : public FileLock {
 public:
  explicit PosixFileLock(int fd) : fd_(fd) {}
  ~PosixFileLock() override {
    ::flock(fd_, LOCK_UN);
    ::close(fd_);
  }

 private:
  int fd_;
};

class PosixEnv : public Env {
 public:
  Status new_writable_file(const std::string& path, bool append,
                           std::unique_ptr<WritableFile>* out) override {
    int flags = O_WRONLY | O_CREAT | O_CLOEXEC | (append ? O_APPEND : O_TRUNC);
    int fd = ::open(path.c_str(), flags, 0644);
    if (fd < 0) return posix_error("open for writing", path, errno);
    *out = std::make_unique<PosixWritableFile>(path, fd);
    return Status::ok();
  }
  Status new_random_access_file(const std::string& path,
                                std::unique_ptr<RandomAccessFile>* out) override {
    int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return posix_error("open", path, errno);
    *out = std::make_unique<PosixRandomAccessFile>(path, fd);
    return Status::ok();
  }
  Status read_file(const std::string& path, std::string* out) override {
    uint64_t size = 0;
    HV_RETURN_IF_ERROR(file_size(path, &size));
    std::unique_ptr<RandomAccessFile> f;
    HV_RETURN_IF_ERROR(new_random_access_file(path, &f));
    return f->read(0, size, out);
  }
  bool file_exists(const std::string& path) override { return ::access(path.c_str(), F_OK) == 0; }
  Status file_size(const std::string& path, uint64_t* size) override {
    struct stat st;
    if (::stat(path.c_str(), &st) != 0) return posix_error("stat", path, errno);
    *size = static_cast<uint64_t>(st.st_size);
    return Status::ok();
  }
  Status list_dir(const std::string& path, std::vector<std::string>* names) override {
    names->clear();
    DIR* d = ::opendir(path.c_str());
    if (!d) return posix_error("opendir", path, errno);
    while (struct dirent* e = ::readdir(d)) {
      std::string n = e->d_name;
      if (n != "." && n != "..") names->push_back(n);
    }
    ::closedir(d);
    return Status::ok();
  }
  Status create_dirs(const std::string& path) override {
    if (path.empty()) return Status::ok();
    struct stat st;
    if (::stat(path.c_str(), &st) == 0) {
      if (S_ISDIR(st.st_mode)) return Status::ok();
      return Status::io_error(path + ": exists and is not a directory");
    }
    std::string parent = dir_name(path);
    if (parent != path) HV_RETURN_IF_ERROR(create_dirs(parent));
    if (::mkdir(path.c_str(), 0755) != 0 && errno != EEXIST) {
      return posix_error("mkdir", path, errno);
    }
    return Status::ok();
  }
  Status remove_file(const std::string& path) override {
    if (::unlink(path.c_str()) != 0) return posix_error("unlink", path, errno);
    return Status::ok();
  }
  Status rename_file(const std::string& from, const std::string& to) override {
    if (::rename(from.c_str(), to.c_str()) != 0) return posix_error("rename to " + to, from, errno);
    return Status::ok();
  }
  Status sync_file(const std::string& path) override { return fsync_path(path, O_RDONLY, ""); }
  Status sync_dir(const std::string& dir) override {
    return fsync_path(dir, O_RDONLY | O_DIRECTORY, " dir");
  }
  Status lock_file(const std::string& path, std::unique_ptr<FileLock>* lock) override {
    int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) return posix_error("open lock", path, errno);
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      int err = errno;
      ::close(fd);
      if (err == EWOULDBLOCK) {
        return Status::busy(path + ": another hv process is writing this store (lock held)");
      }
      return posix_error("flock", path, err);
    }
    *lock = std::make_unique<PosixFileLock>(fd);
    return Status::ok();
  }
};

}  // namespace

Env* Env::posix() {
  static PosixEnv* env = new PosixEnv();  // never destroyed: used by static teardown
  return env;
}

std::string join_path(const std::string& dir, const std::string& name) {
  if (dir.empty()) return name;
  if (dir.back() == '/') return dir + name;
  return dir + "/" + name;
}

std::string dir_name(const std::string& path) {
  size_t p = path.find_last_of('/');
  if (p == std::string::npos) return ".";
  if (p == 0) return "/";
  return path.substr(0, p);
}

Status write_file_atomic(Env* env, const std::string& path, std::string_view data) {
  const std::string tmp = path + ".tmp";
  std::unique_ptr<WritableFile> f;
  HV_RETURN_IF_ERROR(env->new_writable_file(tmp, false, &f));
  Status s = f->append(data);
  if (s.is_ok()) s = f->sync();
  Status c = f->close();
  if (s.is_ok()) s = c;
  if (s.is_ok()) s = env->rename_file(tmp, path);
  if (s.is_ok()) s = env->sync_dir(dir_name(path));
  if (!s.is_ok()) env->remove_file(tmp).ignore_error();
  return s;
}

}  // namespace hv
