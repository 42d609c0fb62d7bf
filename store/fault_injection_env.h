#pragma once
// FaultInjectionEnv: wraps an Env and remembers, per file, how much of it was synced,
// so a test can simulate a power cut (drop_unsynced_data), a failing or full disk
// (fail_sync, write faults: EIO, ENOSPC, short writes; failing reads) or a process
// killed at a chosen file operation (kill_at_op). Modeled on LevelDB's
// db/fault_injection_test.cc.
// Thread-safety: safe for concurrent use (one mutex).

#include <functional>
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
  void set_fail_sync(bool fail) { set_fail_syncs_after(fail ? 0 : -1); }
  // After n more successful syncs (of files and folders), every sync fails (n < 0: never).
  void set_fail_syncs_after(long n) {
    std::lock_guard<std::mutex> l(mu_);
    syncs_left_ = n;
  }
  // How an injected append failure looks: EIO, ENOSPC (nothing of it written), or a
  // short write (the first half of the data reaches the file, then ENOSPC).
  enum class WriteFault { kIO, kNoSpace, kShortWrite };
  // After n more successful appends, every append fails (n < 0: never).
  void set_fail_appends_after(long n, WriteFault fault = WriteFault::kIO) {
    std::lock_guard<std::mutex> l(mu_);
    appends_left_ = n;
    write_fault_ = fault;
  }
  // Every read (read_file and positional reads) fails with EIO.
  void set_fail_reads(bool fail) {
    std::lock_guard<std::mutex> l(mu_);
    fail_reads_ = fail;
  }
  // The process kills itself with SIGKILL at its n-th file operation from now (a
  // creation, append, sync, rename or removal; an append is first torn in half), so a
  // crash test can stop a run at any point of its I/O. n <= 0: never.
  void set_kill_at_op(long n) {
    std::lock_guard<std::mutex> l(mu_);
    kill_at_ = n > 0 ? ops_ + n : 0;
  }
  // File operations (as kill_at_op counts them), appends and syncs so far.
  long ops() {
    std::lock_guard<std::mutex> l(mu_);
    return ops_;
  }
  long appends() {
    std::lock_guard<std::mutex> l(mu_);
    return appends_;
  }
  long syncs() {
    std::lock_guard<std::mutex> l(mu_);
    return syncs_;
  }
  Env* base() const { return base_; }

  Status new_writable_file(const std::string& path, bool append,
                           std::unique_ptr<WritableFile>* out) override;
  Status new_random_access_file(const std::string& path,
                                std::unique_ptr<RandomAccessFile>* out) override;
  Status read_file(const std::string& path, std::string* out) override {
    HV_RETURN_IF_ERROR(on_read(path));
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
  Status sync_file(const std::string& path) override;
  Status sync_dir(const std::string& dir) override;
  Status lock_file(const std::string& path, std::unique_ptr<FileLock>* lock) override {
    return base_->lock_file(path, lock);
  }

  // Used by the wrapped files: on_append writes data (or the part a fault lets through)
  // to base.
  Status on_append(const std::string& path, std::string_view data, WritableFile* base);
  Status on_sync(const std::string& path);
  Status on_read(const std::string& path);

 private:
  struct FileState {
    uint64_t size = 0;
    uint64_t synced = 0;
  };
  Env* base_;
  std::mutex mu_;
  std::map<std::string, FileState> files_;      // files written through this Env
  std::set<std::string> unsynced_new_entries_;  // created/renamed-to, dir not synced
  // Counts a file operation; at the chosen one, calls torn (if any) and kills the process.
  void count_op_locked(const std::function<void()>& torn = {});
  // Counts a sync; whether it is to fail.
  bool sync_fails_locked();
  long syncs_left_ = -1;
  bool fail_reads_ = false;
  long appends_left_ = -1;
  WriteFault write_fault_ = WriteFault::kIO;
  long ops_ = 0, kill_at_ = 0, appends_ = 0, syncs_ = 0;
};

}  // namespace hv
