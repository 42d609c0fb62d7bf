#pragma once
// FaultInjectionEnv: wraps an Env and remembers, per file, how much of it was synced,
// so a test can simulate a power cut (drop_unsynced_data) or failing disk (fail_sync,
// fail_appends_after). Modeled on LevelDB's db/fault_injection_test.cc.
// Thread-safety: safe for concurrent use (one mutex).

#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>

#include "store/env.h"

namespace hv {

class FaultInjectionEnv : public Env {
 public:
  explicit FaultInjectionEnv(Env* base) : base_(base) {}

  // Truncates every file written through this Env to its last synced length and
  // deletes files created since the last sync_dir of their directory. Renames not
  // followed by a sync_dir are undone the same way (the new name disappears).
  Status drop_unsynced_data();
  void set_fail_sync(bool fail) {
    std::lock_guard<std::mutex> l(mu_);
    fail_sync_ = fail;
  }
  // After n more successful appends, every append fails with IOError (n < 0: never).
  void set_fail_appends_after(long n) {
    std::lock_guard<std::mutex> l(mu_);
    appends_left_ = n;
  }
  Env* base() const { return base_; }

  Status new_writable_file(const std::string& path, bool append,
                           std::unique_ptr<WritableFile>* out) override;
  Status new_random_access_file(const std::string& path,
                                std::unique_ptr<RandomAccessFile>* out) override {
    return base_->new_random_access_file(path, out);
  }
  Status read_file(const std::string& path, std::string* out) override {
    return base_->read_file(path, out);
  }
  bool file_exists(const std::string& path) override { return base_->file_exists(path); }
  Status file_size(const std::string& path, uint64_t* size) override {
    return base_->file_size(path, size);
  }
  Status list_dir(const std::string& path, std::vector<std::string>* names) override {
    return base_->list_dir(path, names);
  }
  Status create_dirs(const std::string& path) override { return base_->create_dirs(path); }
  Status remove_file(const std::string& path) override;
  Status rename_file(const std::string& from, const std::string& to) override;
  Status sync_dir(const std::string& dir) override;
  Status lock_file(const std::string& path, std::unique_ptr<FileLock>* lock) override {
    return base_->lock_file(path, lock);
  }

  // Used by the wrapped files.
  Status on_append(const std::string& path, size_t n);
  Status on_sync(const std::string& path);

 private:
  struct FileState {
    uint64_t size = 0;
    uint64_t synced = 0;
  };
  Env* base_;
  std::mutex mu_;
  std::map<std::string, FileState> files_;       // files written through this Env
  std::set<std::string> unsynced_new_entries_;   // created/renamed-to, dir not synced
  bool fail_sync_ = false;
  long appends_left_ = -1;
};

}  // namespace hv
