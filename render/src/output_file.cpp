// publish_output: fsync, rename, fsync the folder (render/output_file.h).
#include "render/output_file.h"

#include "store/env.h"

namespace hv {

Status publish_output(const std::string& tmp, const std::string& path, Env* env) {
  if (!env) env = Env::posix();
  Status s = env->sync_file(tmp);
  if (!s.is_ok()) {
    env->remove_file(tmp).ignore_error();
    return s.with_context(path + ": cannot make the finished file durable");
  }
  s = env->rename_file(tmp, path);
  if (!s.is_ok()) {
    env->remove_file(tmp).ignore_error();
    return s.with_context(path + ": cannot rename the finished file into place");
  }
  s = env->sync_dir(dir_name(path));
  return s.with_context(dir_name(path) + ": cannot fsync the output folder");
}

Status publish_bytes(const std::string& path, std::string_view bytes, Env* env) {
  return write_file_atomic(env ? env : Env::posix(), path, bytes)
      .with_context(path + ": cannot write the output");
}

}  // namespace hv
