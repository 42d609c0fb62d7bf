#pragma once
// What the crash-loop and I/O-fault tests share (tests/jobs/): an ingest and a job run
// through a chosen Env, and the store states an uninterrupted run passes through.
#include <filesystem>
#include <set>
#include <string>

#include "ingest/ingest.h"
#include "jobs/job.h"
#include "jobs/runner.h"
#include "store/store.h"
#include "tests/support/test_support.h"

namespace hv::test {

// Ingests `cap` into `store` (created, or opened as writer if it exists) through env,
// with 4-frame tiles and checkpoints every 2 frames, so a failure can fall between them.
inline Status ingest_into(const Capture& cap, const std::string& store, Env* env, bool resume) {
  std::unique_ptr<Store> st;
  if (Store::exists(env, store)) {
    HV_RETURN_IF_ERROR(Store::open(env, store, OpenMode::kWriter, 1 << 20, &st));
  } else {
    StoreOptions so;
    so.grid.fps = cap.fps;
    so.grid.cell_frames = 4;
    HV_RETURN_IF_ERROR(Store::create(env, store, so, 1 << 20, &st));
  }
  IngestOptions io;
  io.resume = resume;
  io.threads = 2;
  io.checkpoint_frames = 2;
  IngestReport r;
  return ingest_capture(cap, st.get(), io, &r);
}

// Runs the job file at job_path through env, on 2 threads, journalling to `journal`.
inline Status run_job_file(const std::string& job_path, Env* env, bool resume,
                           const std::string& journal) {
  Job job;
  HV_RETURN_IF_ERROR(parse_job(job_path, {}, &job));
  RunOptions ro;
  ro.env = env;
  ro.threads = 2;
  ro.resume = resume;
  ro.journal = journal;
  RunReport rep;
  return run_job(job, ro, &rep);
}

// The digests of every version of a store, of an empty store and of "no store yet": the
// states a run that made `store` passed through.
inline std::set<std::string> state_digests(const std::string& store) {
  std::set<std::string> out{"no store"};
  {
    ScratchDir empty("empty-store");
    std::unique_ptr<Store> e;
    if (Store::create(Env::posix(), empty / "s", StoreOptions{}, 1 << 20, &e).is_ok()) {
      e.reset();
      out.insert(store_digest(empty / "s"));
    }
  }
  std::unique_ptr<Store> s;
  if (!Store::open(Env::posix(), store, OpenMode::kReadOnly, 1 << 20, &s).is_ok()) return out;
  for (const StoreVersion& v : s->history())
    out.insert(store_digest(store, Env::posix(), v.version));
  return out;
}

// "no store", or the store's digest.
inline std::string digest_or_none(const std::string& store) {
  return std::filesystem::exists(std::filesystem::path(store) / "CURRENT") ? store_digest(store)
                                                                           : "no store";
}

// A render job over frames [0, last]: PNG and EXR frames at 48 x 36 and PLY points.
inline std::string render_job(const std::string& store, const std::string& out, int last) {
  return "[job]\nstore = \"" + store + "\"\nframes = [0, " + std::to_string(last) +
         "]\n\n[[step]]\nop = \"ops.slice\"\n\n"
         "[[step]]\nop = \"render.splat\"\ncamera = \"orbit\"\nwidth = 48\nheight = 36\n"
         "output = \"" +
         out +
         "/f-{frame:03}\"\n\n"
         "[[step]]\nop = \"export.points\"\nformat = \"ply\"\noutput = \"" +
         out + "/p-{frame:03}.ply\"\n";
}

}  // namespace hv::test
