// An Env that keeps every file in memory (after LevelDB's helpers/memenv).
#include <map>
#include <memory>
#include <mutex>
#include <set>

#include "store/env.h"

namespace hv {
namespace {

struct MemFile {
  std::mutex mu;
  std::string data;
};

class MemEnv;

class MemWritableFile : public WritableFile {
 public:
  explicit MemWritableFile(std::shared_ptr<MemFile> f) : f_(std::move(f)) {}
  Status append(std::string_view data) override {
    std::lock_guard<std::mutex> l(f_->mu);
    f_->data.append(data);
    return Status::ok();
  }
  Status sync() override { return Status::ok(); }
  Status close() override { return Status::ok(); }

 private:
  std::shared_ptr<MemFile> f_;
};

class MemRandomAccessFile : public RandomAccessFile {
 public:
  MemRandomAccessFile(std::string path, std::shared_ptr<MemFile> f)
      : path_(std::move(path)), f_(std::move(f)) {}
  Status read(uint64_t offset, size_t n, std::string* out) const override {
    std::lock_guard<std::mutex> l(f_->mu);
    if (offset + n > f_->data.size()) {
      return Status::io_error(path_ + ": truncated read at offset " + std::to_string(offset));
    }
    out->assign(f_->data, offset, n);
    return Status::ok();
  }

 private:
  std::string path_;
  std::shared_ptr<MemFile> f_;
};

class MemEnv : public Env {
 public:
  class MemLock : public FileLock {
   public:
    MemLock(MemEnv* env, std::string path) : env_(env), path_(std::move(path)) {}
    ~MemLock() override {
      std::lock_guard<std::mutex> l(env_->mu_);
      env_->locks_.erase(path_);
    }

   private:
    MemEnv* env_;
    std::string path_;
  };

  Status new_writable_file(const std::string& path, bool append,
                           std::unique_ptr<WritableFile>* out) override {
    std::lock_guard<std::mutex> l(mu_);
    auto& f = files_[path];
    if (!f || !append) f = std::make_shared<MemFile>();
    *out = std::make_unique<MemWritableFile>(f);
    return Status::ok();
  }
  Status new_random_access_file(const std::string& path,
                                std::unique_ptr<RandomAccessFile>* out) override {
    std::lock_guard<std::mutex> l(mu_);
    auto it = files_.find(path);
    if (it == files_.end()) return Status::not_found(path + ": no such file");
    *out = std::make_unique<MemRandomAccessFile>(path, it->second);
    return Status::ok();
  }
  Status read_file(const std::string& path, std::string* out) override {
    std::lock_guard<std::mutex> l(mu_);
    auto it = files_.find(path);
    if (it == files_.end()) return Status::not_found(path + ": no such file");
    std::lock_guard<std::mutex> fl(it->second->mu);
    *out = it->second->data;
    return Status::ok();
  }
  bool file_exists(const std::string& path) override {
    std::lock_guard<std::mutex> l(mu_);
    return files_.count(path) > 0 || dirs_.count(path) > 0;
  }
  Status file_size(const std::string& path, uint64_t* size) override {
    std::lock_guard<std::mutex> l(mu_);
    auto it = files_.find(path);
    if (it == files_.end()) return Status::not_found(path + ": no such file");
    std::lock_guard<std::mutex> fl(it->second->mu);
    *size = it->second->data.size();
    return Status::ok();
  }
  Status list_dir(const std::string& path, std::vector<std::string>* names) override {
    std::lock_guard<std::mutex> l(mu_);
    names->clear();
    const std::string prefix = path.back() == '/' ? path : path + "/";
    for (const auto& [p, f] : files_) {
      if (p.compare(0, prefix.size(), prefix) == 0 &&
          p.find('/', prefix.size()) == std::string::npos) {
        names->push_back(p.substr(prefix.size()));
      }
    }
    return Status::ok();
  }
  Status create_dirs(const std::string& path) override {
    std::lock_guard<std::mutex> l(mu_);
    dirs_.insert(path);
    return Status::ok();
  }
  Status remove_file(const std::string& path) override {
    std::lock_guard<std::mutex> l(mu_);
    if (files_.erase(path) == 0) return Status::not_found(path + ": no such file");
    return Status::ok();
  }
  Status rename_file(const std::string& from, const std::string& to) override {
    std::lock_guard<std::mutex> l(mu_);
    auto it = files_.find(from);
    if (it == files_.end()) return Status::not_found(from + ": no such file");
    files_[to] = it->second;
    files_.erase(from);
    return Status::ok();
  }
  Status sync_file(const std::string& path) override {
    return file_exists(path) ? Status::ok() : Status::not_found(path + ": no such file");
  }
  Status sync_dir(const std::string&) override { return Status::ok(); }
  Status lock_file(const std::string& path, std::unique_ptr<FileLock>* lock) override {
    std::lock_guard<std::mutex> l(mu_);
    if (!locks_.insert(path).second) {
      return Status::busy(path + ": another writer holds this store's lock");
    }
    *lock = std::make_unique<MemLock>(this, path);
    return Status::ok();
  }

 private:
  std::mutex mu_;
  std::map<std::string, std::shared_ptr<MemFile>> files_;
  std::set<std::string> dirs_;
  std::set<std::string> locks_;
};

}  // namespace

std::unique_ptr<Env> new_mem_env() { return std::make_unique<MemEnv>(); }

}  // namespace hv
