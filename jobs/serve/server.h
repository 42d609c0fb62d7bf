#pragma once
// hv serve: the interactive editor (paper Sect. 3-5) as a local web page over the same
// library the CLI calls (docs/serve.md). The page's views are rendered by render.splat's
// code (jobs/serve/preview.h); every action the page applies is a job step run by the job
// runner as `hv run` runs it, and saved in the editor's job file (jobs/serve/editor_job.h).
//
// Safety: it binds to 127.0.0.1 unless told otherwise; every request must carry the
// session token (the printed URL holds it) and a Host (and Origin, when sent) of the
// served address, so neither another local user nor a web page in the same browser can
// drive it (DNS rebinding, CSRF). It serves its own page and nothing else from disk.

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "store/base/status.h"

namespace hv {

struct ServeOptions {
  std::string store;        // the store folder
  std::string job;          // the editor's job file ("" = STORE's folder/STORE-NAME-edit.toml)
  bool job_exists = false;  // open the job's steps (--job), else start a new job there
  std::string bind = "127.0.0.1";
  // Other names the page may be reached by (Host headers), e.g. the machine's name when
  // bound to 0.0.0.0 (then its host name is allowed too); loopback names always are.
  std::vector<std::string> allow_hosts;
  int port = 0;  // 0: a free port
  size_t mem_bytes = size_t{1} << 30;
  std::string token;  // "" = a random one
  size_t max_body_bytes = size_t{4} << 20;
  // A view asked for as a draft (while the camera moves) splats at most about this many
  // of the frame's samples: 300,000 keep a drag of the MSR footage near 55 ms.
  size_t draft_samples = 300000;
};

class EditorServer {
 public:
  ~EditorServer();
  static Status create(const ServeOptions& options, std::unique_ptr<EditorServer>* out);
  // Binds the listening socket; *port is the port bound.
  Status bind(int* port);
  // The page's address, with the session token.
  std::string url() const;
  // Serves until stop() (from another thread or a signal handler's thread).
  void run();
  void stop();

 private:
  EditorServer();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The page's files, built into the binary (jobs/serve/page/).
struct PageFile {
  const char* name;
  const char* type;
  const char* text;
};
const PageFile* page_files();  // ends with {nullptr, nullptr, nullptr}

}  // namespace hv
