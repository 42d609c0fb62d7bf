#pragma once
// Env: the one seam through which hv touches the file system (after LevelDB's Env).
// Every byte the store writes or reads goes through an Env, so tests can swap in an
// in-memory Env or a fault-injecting one (drop unsynced data, fail fsync).
// Thread-safety: all Env implementations are safe for concurrent use; a file object
// returned by an Env is used by one thread at a time.

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "store/base/status.h"

namespace hv {

// A file opened for sequential appends. Data is durable only after sync() returns ok.
class WritableFile {
 public:
  virtual ~WritableFile() = default;
  virtual Status append(std::string_view data) = 0;
  virtual Status sync() = 0;   // fsync: data appended so far survives a crash
  virtual Status close() = 0;  // idempotent; does not imply sync
};

// A file opened for positional reads. read() is safe to call from several threads.
class RandomAccessFile {
 public:
  virtual ~RandomAccessFile() = default;
  // Reads n bytes at offset into *out; a short read is an IOError naming the file.
  virtual Status read(uint64_t offset, size_t n, std::string* out) const = 0;
};

// An exclusive lock held on a path until released (or the process dies).
class FileLock {
 public:
  virtual ~FileLock() = default;
};

class Env {
 public:
  virtual ~Env() = default;

  // The process-wide POSIX Env. Never deleted.
  static Env* posix();

  // Creates (truncating) or, with append, opens-for-append the file at path.
  virtual Status new_writable_file(const std::string& path, bool append,
                                   std::unique_ptr<WritableFile>* out) = 0;
  virtual Status new_random_access_file(const std::string& path,
                                        std::unique_ptr<RandomAccessFile>* out) = 0;
  virtual Status read_file(const std::string& path, std::string* out) = 0;
  virtual bool file_exists(const std::string& path) = 0;
  virtual Status file_size(const std::string& path, uint64_t* size) = 0;
  // Names (not paths) of the entries of a directory.
  virtual Status list_dir(const std::string& path, std::vector<std::string>* names) = 0;
  virtual Status create_dirs(const std::string& path) = 0;  // mkdir -p
  virtual Status remove_file(const std::string& path) = 0;
  virtual Status rename_file(const std::string& from, const std::string& to) = 0;  // atomic
  // fsync of a whole file written by other means (an image library's output).
  virtual Status sync_file(const std::string& path) = 0;
  // Makes creations, renames and removals inside dir durable.
  virtual Status sync_dir(const std::string& dir) = 0;
  // Takes an exclusive lock; Busy if another holder (process or object) has it.
  virtual Status lock_file(const std::string& path, std::unique_ptr<FileLock>* lock) = 0;
};

// An Env holding every file in memory. For hermetic tests; independent of the disk.
std::unique_ptr<Env> new_mem_env();

// Writes data to path, fsyncs it: tmp file + sync + rename + sync_dir, so that a
// crash leaves either the old file or the new one, never a torn one.
Status write_file_atomic(Env* env, const std::string& path, std::string_view data);

std::string join_path(const std::string& dir, const std::string& name);
std::string dir_name(const std::string& path);

}  // namespace hv
