#include "store/fault_injection_env.h"

namespace hv {
namespace {

class FaultWritableFile : public WritableFile {
 public:
  FaultWritableFile(FaultInjectionEnv* env, std::string path, std::unique_ptr<WritableFile> base)
      : env_(env), path_(std::move(path)), base_(std::move(base)) {}
  Status append(std::string_view data) override {
    HV_RETURN_IF_ERROR(env_->on_append(path_, data.size()));
    return base_->append(data);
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

Status FaultInjectionEnv::new_writable_file(const std::string& path, bool append,
                                            std::unique_ptr<WritableFile>* out) {
  std::unique_ptr<WritableFile> base;
  {
    std::lock_guard<std::mutex> l(mu_);
    bool existed = base_->file_exists(path);
    uint64_t size = 0;
    if (existed && append) base_->file_size(path, &size);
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

Status FaultInjectionEnv::on_append(const std::string& path, size_t n) {
  std::lock_guard<std::mutex> l(mu_);
  if (appends_left_ == 0) return Status::io_error(path + ": injected write failure");
  if (appends_left_ > 0) --appends_left_;
  files_[path].size += n;
  return Status::ok();
}

Status FaultInjectionEnv::on_sync(const std::string& path) {
  std::lock_guard<std::mutex> l(mu_);
  if (fail_sync_) return Status::io_error(path + ": injected fsync failure");
  FileState& st = files_[path];
  st.synced = st.size;
  return Status::ok();
}

Status FaultInjectionEnv::remove_file(const std::string& path) {
  {
    std::lock_guard<std::mutex> l(mu_);
    files_.erase(path);
    unsynced_new_entries_.erase(path);
  }
  return base_->remove_file(path);
}

Status FaultInjectionEnv::rename_file(const std::string& from, const std::string& to) {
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
    if (fail_sync_) return Status::io_error(dir + ": injected directory fsync failure");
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
    base_->remove_file(p);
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
