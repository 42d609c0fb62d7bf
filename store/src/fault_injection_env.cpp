#include "store/fault_injection_env.h"

#include <csignal>

namespace hv {
namespace {

class FaultRandomAccessFile : public RandomAccessFile {
 public:
  FaultRandomAccessFile(FaultInjectionEnv* env, std::string path,
                        std::unique_ptr<RandomAccessFile> base)
      : env_(env), path_(std::move(path)), base_(std::move(base)) {}
  Status read(uint64_t offset, size_t n, std::string* out) const override {
    HV_RETURN_IF_ERROR(env_->on_read(path_));
    return base_->read(offset, n, out);
  }

 private:
  FaultInjectionEnv* env_;
  std::string path_;
  std::unique_ptr<RandomAccessFile> base_;
};

class FaultWritableFile : public WritableFile {
 public:
  FaultWritableFile(FaultInjectionEnv* env, std::string path, std::unique_ptr<WritableFile> base)
      : env_(env), path_(std::move(path)), base_(std::move(base)) {}
  Status append(std::string_view data) override {
    return env_->on_append(path_, data, base_.get());
  }
  Status sync() override {
    HV_RETURN_IF_ERROR(env_->on_sync(path_));
    return base_->sync();
  }
  Status close() override { return base_->close(); }

 private:
  FaultInjectionEnv* env_;
  std::string path_;
  std::unique_ptr<WritableFile> base_;
};

}  // namespace

void FaultInjectionEnv::count_op_locked(const std::function<void()>& torn) {
  ++ops_;
  if (kill_at_ == 0 || ops_ != kill_at_) return;
  if (torn) torn();
  ::raise(SIGKILL);
}

bool FaultInjectionEnv::sync_fails_locked() {
  ++syncs_;
  if (syncs_left_ == 0) return true;
  if (syncs_left_ > 0) --syncs_left_;
  return false;
}

Status FaultInjectionEnv::new_random_access_file(const std::string& path,
                                                 std::unique_ptr<RandomAccessFile>* out) {
  std::unique_ptr<RandomAccessFile> base;
  HV_RETURN_IF_ERROR(base_->new_random_access_file(path, &base));
  *out = std::make_unique<FaultRandomAccessFile>(this, path, std::move(base));
  return Status::ok();
}

Status FaultInjectionEnv::on_read(const std::string& path) {
  std::lock_guard<std::mutex> l(mu_);
  if (fail_reads_) return Status::io_error(path + ": read: Input/output error (injected)");
  return Status::ok();
}

Status FaultInjectionEnv::new_writable_file(const std::string& path, bool append,
                                            std::unique_ptr<WritableFile>* out) {
  std::unique_ptr<WritableFile> base;
  {
    std::lock_guard<std::mutex> l(mu_);
    count_op_locked();
    bool existed = base_->file_exists(path);
    uint64_t size = 0;
    if (existed && append) base_->file_size(path, &size).ignore_error();
    FileState& st = files_[path];
    if (!append) {
      st.size = 0;
      st.synced = 0;
    } else if (!existed) {
      st = FileState{};
    } else if (st.size < size) {
      st.size = size;
      st.synced = std::max(st.synced, size);  // written before we watched: assume durable
    }
    if (!existed) unsynced_new_entries_.insert(path);
  }
  HV_RETURN_IF_ERROR(base_->new_writable_file(path, append, &base));
  *out = std::make_unique<FaultWritableFile>(this, path, std::move(base));
  return Status::ok();
}

Status FaultInjectionEnv::on_append(const std::string& path, std::string_view data,
                                    WritableFile* base) {
  std::lock_guard<std::mutex> l(mu_);
  count_op_locked(
      [&] { base->append(data.substr(0, data.size() / 2)).ignore_error(); });  // the torn half
  ++appends_;
  if (appends_left_ == 0) {
    if (write_fault_ == WriteFault::kIO)
      return Status::io_error(path + ": write: Input/output error (injected)");
    size_t kept = 0;
    if (write_fault_ == WriteFault::kShortWrite) {
      kept = data.size() / 2;
      HV_RETURN_IF_ERROR(base->append(data.substr(0, kept)));
    }
    files_[path].size += kept;
    return Status::io_error(
        path + ": write: No space left on device (injected" +
        (kept ? ", after a short write of " + std::to_string(kept) + " bytes)" : ")"));
  }
  if (appends_left_ > 0) --appends_left_;
  files_[path].size += data.size();
  return base->append(data);
}

Status FaultInjectionEnv::sync_file(const std::string& path) {
  {
    std::lock_guard<std::mutex> l(mu_);
    count_op_locked();
    if (sync_fails_locked())
      return Status::io_error(path + ": fsync: Input/output error (injected)");
    auto it = files_.find(path);
    if (it != files_.end()) it->second.synced = it->second.size;
  }
  return base_->sync_file(path);
}

Status FaultInjectionEnv::on_sync(const std::string& path) {
  std::lock_guard<std::mutex> l(mu_);
  count_op_locked();
  if (sync_fails_locked()) return Status::io_error(path + ": fsync: Input/output error (injected)");
  FileState& st = files_[path];
  st.synced = st.size;
  return Status::ok();
}

Status FaultInjectionEnv::remove_file(const std::string& path) {
  {
    std::lock_guard<std::mutex> l(mu_);
    count_op_locked();
    files_.erase(path);
    unsynced_new_entries_.erase(path);
  }
  return base_->remove_file(path);
}

Status FaultInjectionEnv::rename_file(const std::string& from, const std::string& to) {
  {
    std::lock_guard<std::mutex> l(mu_);
    count_op_locked();
  }
  HV_RETURN_IF_ERROR(base_->rename_file(from, to));
  std::lock_guard<std::mutex> l(mu_);
  auto it = files_.find(from);
  if (it != files_.end()) {
    files_[to] = it->second;
    files_.erase(it);
  }
  unsynced_new_entries_.erase(from);
  unsynced_new_entries_.insert(to);
  return Status::ok();
}

Status FaultInjectionEnv::sync_dir(const std::string& dir) {
  {
    std::lock_guard<std::mutex> l(mu_);
    count_op_locked();
    if (sync_fails_locked())
      return Status::io_error(dir + ": fsync: Input/output error (injected)");
    for (auto it = unsynced_new_entries_.begin(); it != unsynced_new_entries_.end();) {
      if (dir_name(*it) == dir) {
        it = unsynced_new_entries_.erase(it);
      } else {
        ++it;
      }
    }
  }
  return base_->sync_dir(dir);
}

Status FaultInjectionEnv::drop_unsynced_data() {
  std::lock_guard<std::mutex> l(mu_);
  for (const std::string& p : unsynced_new_entries_) {
    base_->remove_file(p).ignore_error();
    files_.erase(p);
  }
  unsynced_new_entries_.clear();
  for (auto& [path, st] : files_) {
    if (st.synced >= st.size) continue;
    std::string data;
    HV_RETURN_IF_ERROR(base_->read_file(path, &data));
    data.resize(st.synced);
    std::unique_ptr<WritableFile> f;
    HV_RETURN_IF_ERROR(base_->new_writable_file(path, false, &f));
    HV_RETURN_IF_ERROR(f->append(data));
    HV_RETURN_IF_ERROR(f->close());
    st.size = st.synced;
  }
  return Status::ok();
}

}  // namespace hv
