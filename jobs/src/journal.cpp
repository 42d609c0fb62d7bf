// A job run's journal (journal.h).
#include "jobs/src/journal.h"

#include <unistd.h>

#include <chrono>
#include <sstream>

#include "store/base/hash.h"

namespace hv {
namespace {

const std::string kRunTag = "# hv job run ";

// The length of text's complete lines: a last line without its newline was torn by a kill.
size_t whole_lines(const std::string& text) {
  const size_t nl = text.rfind('\n');
  return nl == std::string::npos ? 0 : nl + 1;
}

}  // namespace

std::string Journal::stem(const std::string& job_path, const std::string& job_text,
                          const std::string& variant) {
  if (job_path == "<stdin>") return "hv-stdin-" + fnv1a_hex(job_text).substr(0, 8);
  return job_path + (variant.empty() ? "" : "." + fnv1a_hex(variant).substr(0, 8));
}

std::string Journal::shard_path(const std::string& stem, int shard, int shards) {
  return stem + ".shard-" + std::to_string(shard) + "-of-" + std::to_string(shards) + ".journal";
}

std::string Journal::Lines::run_id() const {
  return run.rfind(kRunTag, 0) == 0 ? run.substr(kRunTag.size()) : "";
}

Status Journal::read(Env* env, const std::string& path, Lines* out) {
  std::string text;
  HV_RETURN_IF_ERROR(env->read_file(path, &text));
  text.resize(whole_lines(text));
  std::istringstream in(text);
  std::getline(in, out->run);
  std::getline(in, out->header);
  for (std::string line; std::getline(in, line);) {
    if (!line.empty()) out->units.push_back(line);
  }
  return Status::ok();
}

Status Journal::begin(Env* env, const std::string& path, bool continue_existing,
                      const std::string& seed) {
  path_ = path;
  std::string text;
  if (continue_existing && env->file_exists(path)) HV_RETURN_IF_ERROR(env->read_file(path, &text));
  // A torn last line is cut off before the journal grows (a torn run line leaves nothing,
  // and the run starts over).
  if (const size_t whole = whole_lines(text); whole != text.size()) {
    text.resize(whole);
    if (!text.empty()) HV_RETURN_IF_ERROR(write_file_atomic(env, path, text));
  }
  if (!text.empty()) {
    std::istringstream in(text);
    std::string line;
    std::getline(in, line);
    if (line.rfind(kRunTag, 0) != 0 || line.size() == kRunTag.size()) {
      return Status::invalid_argument(
          path +
          ": not a journal of this hv (its first line should name the run); "
          "run without --resume to start over");
    }
    run_id_ = line.substr(kRunTag.size());
    while (std::getline(in, line)) lines_.push_back(line);
    resumed_ = true;
    return env->new_writable_file(path, true, &file_);
  }
  run_id_ = fnv1a_hex(seed + "|" + path + "|" +
                      std::to_string(std::chrono::system_clock::now().time_since_epoch().count()) +
                      "|" + std::to_string(::getpid()));
  HV_RETURN_IF_ERROR(env->new_writable_file(path, false, &file_));
  HV_RETURN_IF_ERROR(file_->append(kRunTag + run_id_ + "\n"));
  return file_->sync();
}

Status Journal::open(const std::string& header, std::set<std::string>* done) {
  if (resumed_ && !lines_.empty()) {
    if (lines_[0] != header) {
      return Status::invalid_argument(path_ +
                                      ": this journal belongs to another version of the job or "
                                      "the store; run without --resume to start over");
    }
    for (size_t i = 1; i < lines_.size(); ++i) {
      if (!lines_[i].empty()) done->insert(lines_[i]);  // a torn last line matches nothing
    }
    return Status::ok();
  }
  HV_RETURN_IF_ERROR(file_->append(header + "\n"));
  return file_->sync();
}

Status Journal::append(const std::string& unit) {
  HV_RETURN_IF_ERROR(file_->append(unit + "\n"));
  return file_->sync();
}

Status Journal::append_all(const std::vector<std::string>& units) {
  for (const std::string& u : units) HV_RETURN_IF_ERROR(file_->append(u + "\n"));
  return file_->sync();
}

}  // namespace hv
