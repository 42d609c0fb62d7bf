// hv submit: a job as a Slurm farm run (docs/farm.md). Writes the plan, three batch
// scripts, into a folder beside the job and submits them with sbatch dependencies: the
// store-writing steps once, then an array of per-frame shards, then the finalize task
// that merges the shards' journals and encodes the MP4s. Prints the job ids and returns.
#include <unistd.h>

#include <array>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "jobs/cli/commands.h"
#include "jobs/job.h"
#include "jobs/runner.h"
#include "jobs/system/resources.h"
#include "jobs/system/spawn.h"

namespace hv::cli {
namespace {

struct SubmitArgs {
  std::string job;
  int shards = 0;
  std::vector<std::string> set;
  std::string frames, mem = "1G", partition, plan_dir, hv;
  std::vector<std::string> slurm_opts;
  int threads = 0;
  bool dry_run = false, json = false;
};

// One shell word: single-quoted, a ' inside as '\''. The scripts are read by bash on the
// nodes; everything hv itself runs gets its arguments as a vector (jobs/system/spawn.h).
std::string quote(const std::string& s) {
  std::string o = "'";
  for (char c : s) o += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return o + "'";
}

std::string absolute(const std::string& p) {
  return std::filesystem::absolute(p).lexically_normal().string();
}

// The path of the running hv (the nodes run the same binary from the shared file system).
std::string self_path() {
  std::error_code ec;
  const auto p = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("hv") : p.string();
}

// What a task asks Slurm for: hv's --mem budget plus what the process holds beyond it
// (code, libraries, thread stacks), in MiB.
constexpr size_t kTaskOverheadMiB = 128;

Status write_script(const std::string& path, const std::string& name, const std::string& log,
                    const std::string& body, const SubmitArgs& a, size_t mem_bytes) {
  std::ofstream f(path);
  f << "#!/bin/bash\n# Written by hv submit; run by sbatch.\n#SBATCH --job-name=" << name
    << "\n#SBATCH --output=" << log
    << "\n#SBATCH --open-mode=append\n#SBATCH --ntasks=1\n";  // append: a requeued task's log keeps
                                                              // the first try
  f << "#SBATCH --mem="
    << (mem_bytes + (size_t{1} << 20) - 1) / (size_t{1} << 20) + kTaskOverheadMiB << "M\n";
  if (a.threads > 0) f << "#SBATCH --cpus-per-task=" << a.threads << "\n";
  f << "set -eu\n" << body << "\n";
  f.close();
  if (!f) return Status::io_error(path + ": cannot write");
  std::filesystem::permissions(path, std::filesystem::perms::owner_all |
                                         std::filesystem::perms::group_read |
                                         std::filesystem::perms::others_read);
  return Status::ok();
}

// sbatch --parsable ...: the job id it prints, or an error naming the command.
Status sbatch(const std::vector<std::string>& argv, std::string* id) {
  std::string out;
  const int rc = run_program_capture(argv, &out);
  while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
  if (rc != 0) {
    return Status::io_error("sbatch failed (exit " + std::to_string(rc) + ")" +
                            (out.empty() ? "" : ": " + out));
  }
  *id = out.substr(0, out.find(';'));  // "id" or "id;cluster"
  return Status::ok();
}

int submit(const SubmitArgs& a) {
  const char* cmd = "submit";
  if (a.shards < 1)
    return report_error(cmd, Status::invalid_argument("--shards must be at least 1"));
  std::map<std::string, std::string> vars;
  if (Status v = parse_set_values(a.set, &vars); !v.is_ok()) return report_error(cmd, v);
  int first = 0, last = 0;
  if (!a.frames.empty() && !parse_frame_range(a.frames, &first, &last)) {
    return report_error(
        cmd, Status::invalid_argument("--frames '" + a.frames + "' must be A-B, A:B or A"));
  }
  // The job is parsed here so a bad one fails now, not on the farm.
  const std::string job = absolute(a.job);
  Job parsed;
  Status s = parse_job(job, vars, &parsed);
  if (!s.is_ok()) return report_error(cmd, s);
  bool writes = false;
  for (const JobStep& st : parsed.steps) writes = writes || operator_writes_store(st.op);
  // Planned as the farm will run it, every check of hv run included (the store, the
  // outputs, the largest unit against --mem), so a job that would fail in shard 0 fails here.
  RunOptions plan;
  s = parse_bytes(a.mem, &plan.mem_bytes);
  if (!s.is_ok()) return report_error(cmd, s.with_context("--mem"));
  plan.dry_run = true;
  plan.shards = a.shards;
  for (const auto& [k, v] : vars) plan.variant += k + "=" + v + "\n";
  if (!a.frames.empty()) {
    parsed.first_frame = first;
    parsed.last_frame = last;
    parsed.frames_loc = FileLoc{"--frames " + a.frames, 0, 0};
    plan.variant += "--frames=" + std::to_string(first) + ":" + std::to_string(last) + "\n";
  }
  {
    RunReport planned;
    s = run_job(parsed, plan, &planned);
    if (!s.is_ok()) return report_error(cmd, s);
  }
  // Slurm job names from the job file's ("shot12-shards"), so a queue of several reads.
  std::string stem = std::filesystem::path(job).stem().string();
  for (char& c : stem) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_' && c != '.') c = '_';
  }
  if (stem.size() > 40) stem.resize(40);

  const std::string dir = absolute(a.plan_dir.empty() ? job + ".farm" : a.plan_dir);
  std::error_code ec;
  std::filesystem::create_directories(dir + "/logs", ec);
  if (ec)
    return report_error(
        cmd, Status::io_error(dir + ": cannot create the plan folder (" + ec.message() + ")"));
  const std::string hv = a.hv.empty() ? self_path() : a.hv;
  std::string common = quote(hv) + " run " + quote(job);
  for (const std::string& kv : a.set) common += " --set " + quote(kv);
  if (!a.frames.empty()) common += " --frames " + quote(a.frames);
  common += " --mem " + quote(a.mem);
  if (a.threads > 0) common += " --threads " + std::to_string(a.threads);
  const std::string n = std::to_string(a.shards);
  // A requeued or preempted shard resumes from its own journal.
  for (const auto& [file, name, log, body] : std::vector<std::array<std::string, 4>>{
           {"writes.sh", "hv-" + stem + "-writes", "writes-%j.out",
            "exec " + common + " --writes-only"},
           {"shards.sh", "hv-" + stem + "-shards", "shard-%a-%A.out",
            "exec " + common + " --shard \"${SLURM_ARRAY_TASK_ID}/" + n + "\" --resume"},
           {"finalize.sh", "hv-" + stem + "-finalize", "finalize-%j.out",
            "exec " + common + " --finalize " + n + " --summary " +
                quote(dir + "/summary.json")}}) {
    s = write_script(dir + "/" + file, name, dir + "/logs/" + log, body, a, plan.mem_bytes);
    if (!s.is_ok()) return report_error(cmd, s);
  }
  std::vector<std::string> base = {"sbatch", "--parsable", "--requeue"};
  if (!a.partition.empty()) base.push_back("--partition=" + a.partition);
  base.insert(base.end(), a.slurm_opts.begin(), a.slurm_opts.end());
  // Each task once: submitted, or with --dry-run printed, its id then a placeholder that
  // the later tasks' dependencies name.
  std::vector<std::vector<std::string>> dry_commands;  // --dry-run --json
  auto task = [&](const std::vector<std::string>& extra, const std::string& script,
                  const char* placeholder, std::string* id) -> Status {
    std::vector<std::string> argv = base;
    argv.insert(argv.end(), extra.begin(), extra.end());
    argv.push_back(dir + "/" + script);
    if (!a.dry_run) return sbatch(argv, id);
    std::string t;
    for (const std::string& w : argv) t += (t.empty() ? "" : " ") + w;
    if (a.json) {
      dry_commands.push_back(argv);
    } else {
      std::printf("%s\n", t.c_str());
    }
    *id = placeholder;
    return Status::ok();
  };
  std::string writes_id, shards_id, finalize_id;
  if (writes) {
    s = task({}, "writes.sh", "WRITES", &writes_id);
    if (!s.is_ok()) return report_error(cmd, s);
  }
  std::vector<std::string> shard_extra = {"--array=0-" + std::to_string(a.shards - 1)};
  // A task whose dependency failed is cancelled, not left pending for ever.
  if (writes) {
    shard_extra.push_back("--dependency=afterok:" + writes_id);
    shard_extra.push_back("--kill-on-invalid-dep=yes");
  }
  s = task(shard_extra, "shards.sh", "SHARDS", &shards_id);
  if (!s.is_ok()) {
    return report_error(
        cmd, writes ? s.with_context("the shards (writes job " + writes_id + " is queued)") : s);
  }
  s = task({"--dependency=afterok:" + shards_id, "--kill-on-invalid-dep=yes"}, "finalize.sh",
           "FINALIZE", &finalize_id);
  if (!s.is_ok())
    return report_error(
        cmd, s.with_context("the finalize task (shards job " + shards_id + " is queued)"));
  if (a.dry_run) {
    if (a.json) {
      std::printf("%s\n", nlohmann::json{{"plan", dir},
                                         {"shards", a.shards},
                                         {"job", job},
                                         {"dry_run", true},
                                         {"sbatch", dry_commands}}
                              .dump(2)
                              .c_str());
    }
    std::fprintf(stderr, "hv submit: dry run: the plan is in %s; nothing submitted\n", dir.c_str());
    return 0;
  }
  nlohmann::json out = {{"plan", dir}, {"shards", a.shards}, {"job", job}};
  if (writes) out["writes"] = writes_id;
  out["array"] = shards_id;
  out["finalize"] = finalize_id;
  if (a.json) {
    std::printf("%s\n", out.dump(2).c_str());
  } else {
    if (writes) std::printf("writes:   %s (the store-writing steps, once)\n", writes_id.c_str());
    std::printf("shards:   %s (array 0-%d)\n", shards_id.c_str(), a.shards - 1);
    std::printf(
        "finalize: %s (after every shard succeeds: journals merged, MP4s, %s/summary.json)\n",
        finalize_id.c_str(), dir.c_str());
    std::printf("plan:     %s (scripts; logs/)\n", dir.c_str());
  }
  return 0;
}

}  // namespace

void add_submit(CLI::App& app, int* rc) {
  auto* cmd =
      app.add_subcommand("submit",
                         "Run a job on a Slurm farm: store writes once, frame shards as an array, "
                         "then a finalize task (docs/farm.md)");
  auto a = std::make_shared<SubmitArgs>();
  cmd->add_option("JOB", a->job, "Job file (TOML)")->required();
  cmd->add_option("--shards", a->shards, "Number of frame shards (array tasks)")->required();
  cmd->add_option("--set", a->set, "Set a job variable: NAME=VALUE (repeatable), as for hv run");
  cmd->add_option("--frames", a->frames, "Frame range A-B or A:B, as for hv run");
  cmd->add_option("--mem", a->mem, "Memory budget of each task (hv run --mem)")
      ->capture_default_str();
  cmd->add_option("--threads", a->threads, "Threads per task (and --cpus-per-task); 0: the node's")
      ->check(CLI::Range(0, 4096));
  cmd->add_option("--partition", a->partition, "Slurm partition");
  cmd->add_option("--slurm-opt", a->slurm_opts,
                  "Extra sbatch option, e.g. --slurm-opt=--time=2:00:00 (repeatable)")
      ->allow_extra_args(false);
  cmd->add_option("--plan-dir", a->plan_dir, "Where the scripts and logs go (default: JOB.farm/)");
  cmd->add_option("--hv", a->hv, "hv as the nodes run it (default: this hv's absolute path)");
  cmd->add_flag("--dry-run", a->dry_run,
                "Write the plan and print the sbatch commands; submit nothing");
  cmd->add_flag("--json", a->json, "Print the job ids as JSON");
  cmd->callback([=] { *rc = submit(*a); });
}

}  // namespace hv::cli
