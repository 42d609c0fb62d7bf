#pragma once
// The hv command line: one registration function per subcommand. Each subcommand is a
// thin front over a stage's public header; all real work lives in the stages.

#include <CLI/CLI.hpp>
#include <map>
#include <string>
#include <vector>

#include "store/base/status.h"

namespace hv::cli {

// Exit codes (docs/cli.md): 0 ok, 1 bad input, 2 usage, 3 I/O error, 4 store busy,
// 5 the store is damaged (every Corruption).
int exit_code(const Status& s);
// Prints "hv <command>: error: <message>" to stderr and returns exit_code(s).
int report_error(const std::string& command, const Status& s);

// Each adds its subcommand to `app`; the callback stores its exit code in *rc.
void add_synth(CLI::App& app, int* rc);
void add_capture(CLI::App& app, int* rc);
void add_ingest(CLI::App& app, int* rc);
void add_info(CLI::App& app, int* rc);
void add_check(CLI::App& app, int* rc);    // hv check
void add_log(CLI::App& app, int* rc);      // hv log
void add_revert(CLI::App& app, int* rc);   // hv revert
void add_compact(CLI::App& app, int* rc);  // hv compact
void add_demo(CLI::App& app, int* rc);
void add_run(CLI::App& app, int* rc);    // hv run and hv ops
void add_serve(CLI::App& app, int* rc);  // hv serve

}  // namespace hv::cli

#include "ingest/ingest.h"
#include "ingest/synth/synth.h"

namespace hv::cli {

struct IngestArgs {
  std::string manifest;
  std::string store;
  std::string mem = "1G";
  bool discard_pending = false;
  // A new store's options, their defaults the library's own.
  double cell_m = kDefaultCellMetres;
  int cell_frames = Grid{}.cell_frames;
  std::string codec = codec_name(StoreOptions{}.codec);
  std::string grazing = grazing_name(BackprojectOptions{}.grazing);  // --grazing: drop or clamp
  int zstd_level = StoreOptions{}.zstd_level;
  std::string summary;  // JSON file to write, "" = none
  bool quiet = false;
  IngestOptions options;
};
// The body of 'hv ingest', shared with 'hv demo'. Returns the exit code.
int run_ingest(const IngestArgs& args);
// 'hv demo --shot' (jobs/cli/demo_shot.cpp): the Fig. 10-12 compositing shot in `dir`.
int run_demo_shot(const std::string& dir, const SynthOptions& synth, const IngestArgs& ingest);
// Prints the store summary (text or JSON) of an existing store, of version `version`
// (0: the latest). Returns the exit code.
int print_info(const std::string& store, bool as_json, uint64_t version = 0);
// The store summary as JSON text.
std::string summary_json(const StoreSummary& s);

}  // namespace hv::cli

namespace hv::cli {

struct RunArgs {
  std::string job;
  std::vector<std::string> set;
  std::string mem = "1G";
  int threads = 0;
  bool resume = false;
  std::string shard;
  uint64_t version = 0;  // read this earlier store version (read-only jobs); 0: the latest
  std::string journal;
  std::string summary;
  std::string frames;  // --frames A-B or A:B (or A): overrides job.frames
  bool writes_only = false;
  int finalize = 0;  // --finalize N
  bool dry_run = false;
  bool quiet = false;
};
int run_job_command(const RunArgs& args);
// hv submit (jobs/cli/cmd_submit.cpp).
void add_submit(CLI::App& app, int* rc);
// --set NAME=VALUE values (hv run, hv submit) into *vars; InvalidArgument naming a bad one.
Status parse_set_values(const std::vector<std::string>& set,
                        std::map<std::string, std::string>* vars);
// "A-B", "A:B" or "A" as a frame range; false if it is none of them or B < A.
bool parse_frame_range(const std::string& text, int* first, int* last);

}  // namespace hv::cli
