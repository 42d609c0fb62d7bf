#pragma once
// A job run's journal (docs/farm.md, "Journals"): what makes `hv run --resume` and farm
// shards exact. Line 1 names the run (store-writing steps record it in their versions'
// notes, so a resumed run knows which it committed); line 2, written after the store
// writes, ties the journal to the job text and the store version its frames read; then
// one line a finished unit, each synced before the next unit is reported done. A last
// line without its newline was torn by a kill and counts for nothing.

#include <memory>
#include <set>
#include <string>
#include <vector>

#include "store/base/status.h"
#include "store/env.h"

namespace hv {

class Journal {
 public:
  // JOB[.VARIANT]: the default journals' stem, VARIANT a hash of the --set values. A job
  // piped in ("<stdin>") is named by its text, which holds those values already.
  static std::string stem(const std::string& job_path, const std::string& job_text,
                          const std::string& variant);
  // Shard i/N's journal beside the job.
  static std::string shard_path(const std::string& stem, int shard, int shards);

  // A journal's complete lines: its run line, its header and the units it lists (empty
  // strings where the file is short).
  struct Lines {
    std::string run, header;
    std::vector<std::string> units;
    std::string run_id() const;  // the run line's id, "" if it is not one
  };
  static Status read(Env* env, const std::string& path, Lines* out);

  // Starts the journal at `path` and names the run, synced before anything else happens;
  // `continue_existing` (--resume, --finalize): a journal already there is continued, its
  // torn last line cut off first, and its run kept. `seed` makes the new run's id.
  Status begin(Env* env, const std::string& path, bool continue_existing, const std::string& seed);
  // After the store writes: a continued journal must carry `header` (else the job or the
  // store changed: an error naming the file), and its units go into *done; a new one gets
  // the header.
  Status open(const std::string& header, std::set<std::string>* done);
  // A finished unit, synced.
  Status append(const std::string& unit);
  // Units merged from the shards' journals, synced once after all.
  Status append_all(const std::vector<std::string>& units);

  const std::string& path() const { return path_; }
  const std::string& run_id() const { return run_id_; }

 private:
  std::string path_;
  std::string run_id_;
  bool resumed_ = false;
  std::vector<std::string> lines_;  // of a continued journal, after the run line
  std::unique_ptr<WritableFile> file_;
};

}  // namespace hv
