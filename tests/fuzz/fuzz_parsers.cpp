// hv_fuzz (tests/fuzz/): a mutation fuzzer for hv's parsers of untrusted files
// (docs/reliability.md).
//
// Targets: job files (parse_job), capture manifests (load_capture), and a store's
// manifest (replay through Store::open, read-only and as writer, then check_store),
// the last both as raw mutations and with each mutated record re-framed with a valid
// checksum, so mutations reach the replay logic behind the CRC. Each input runs in a
// forked child under alarm(): a signal is a crash, the alarm a hang; either is saved to
// --findings and makes the run fail. Deterministic for a given --seed.
//
//   build/tests/hv_fuzz --target all --inputs 5000 --seed 1 --timeout 2 --findings
//   build/fuzz-findings
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "ingest/capture.h"
#include "jobs/job.h"
#include "store/check.h"
#include "store/src/manifest_log.h"
#include "store/store.h"
#include "store/tile_codec.h"
#include "tests/fuzz/seed_store.h"
#include "tests/support/test_support.h"

namespace hv {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// Tokens that mean something to TOML or to hv: where mutations find the edge cases.
const std::vector<std::string> kDictionary = {"{frame}",
                                              "{frame:04}",
                                              "{frame:99999}",
                                              "{frame:2147483647}",
                                              "{frame:",
                                              "${",
                                              "${out}",
                                              "${root}",
                                              "}",
                                              "${x}${x}${x}",
                                              "[[step]]",
                                              "[[camera]]",
                                              "[vars]",
                                              "[job]",
                                              "\"\"\"",
                                              "'''",
                                              "=",
                                              "[",
                                              "]",
                                              "{",
                                              "#",
                                              "\\",
                                              "\"",
                                              "'",
                                              "\n",
                                              "\t",
                                              ",",
                                              ".",
                                              "op = \"render.splat\"",
                                              "op = \"export.points\"",
                                              "op = \"ops.slice\"",
                                              "op = \"ops.select.graphcut\"",
                                              "op = \"ops.select\"",
                                              "format = \"drc\"",
                                              "kind = \"line\"",
                                              "camera = \"matrix\"",
                                              "width = ",
                                              "height = ",
                                              "frames = ",
                                              "true",
                                              "false",
                                              "nan",
                                              "inf",
                                              "-inf",
                                              "-0",
                                              "1e308",
                                              "-1e308",
                                              "3.4e38",
                                              "2147483648",
                                              "-2147483649",
                                              "9223372036854775807",
                                              "99999999999999999999",
                                              "0x7fffffff",
                                              "1e-320",
                                              "[0, 3.4e38]",
                                              "[]",
                                              "[[]]",
                                              "{ kind = \"png16\" }",
                                              "K = [[0.0, 0.0, 0.0]]",
                                              "\xff\xfe",
                                              "\xc3\xa9"};

const std::vector<std::string> kNumbers = {
    "0",      "-1",  "1e308",      "-1e308",      "3.4e38",
    "nan",    "inf", "2147483648", "-2147483649", "9223372036854775807",
    "1e-320", "0.5", "65536",      "1e9"};

class Mutator {
 public:
  explicit Mutator(uint64_t seed) : rng_(seed) {}
  size_t below(size_t n) { return n ? std::uniform_int_distribution<size_t>(0, n - 1)(rng_) : 0; }

  std::string text(std::string s, const std::vector<std::string>& corpus) {
    const int n = 1 + static_cast<int>(below(4));
    for (int k = 0; k < n; ++k) {
      const size_t at = below(s.size() + 1);
      switch (below(8)) {
        case 0:  // flip a bit
          if (!s.empty()) s[below(s.size())] ^= static_cast<char>(1 << below(8));
          break;
        case 1:  // delete a run
          if (!s.empty()) s.erase(std::min(at, s.size() - 1), 1 + below(16));
          break;
        case 2:  // insert a random byte
          s.insert(at, 1, static_cast<char>(below(256)));
          break;
        case 3:
        case 4:  // insert a dictionary token
          s.insert(at, kDictionary[below(kDictionary.size())]);
          break;
        case 5: {  // replace a number with an extreme
          const size_t d = s.find_first_of("0123456789", at);
          if (d == std::string::npos) break;
          const size_t e = s.find_first_not_of("0123456789.eE+-", d);
          s.replace(d, (e == std::string::npos ? s.size() : e) - d,
                    kNumbers[below(kNumbers.size())]);
          break;
        }
        case 6: {  // duplicate a line, or splice in one from another seed
          const std::string& from = below(2) ? s : corpus[below(corpus.size())];
          if (from.empty()) break;
          const size_t a = from.rfind('\n', below(from.size()));
          const size_t b = from.find('\n', a == std::string::npos ? 0 : a + 1);
          const std::string line = from.substr(
              a == std::string::npos ? 0 : a + 1,
              (b == std::string::npos ? from.size() : b) - (a == std::string::npos ? 0 : a + 1));
          const size_t nl = s.find('\n', at);
          s.insert(nl == std::string::npos ? s.size() : nl + 1, line + "\n");
          break;
        }
        case 7: {  // repeat a token many times (quadratic blow-ups)
          const std::string& t = kDictionary[below(kDictionary.size())];
          std::string rep;
          const size_t times = 1 + below(2000);
          for (size_t i = 0; i < times; ++i) rep += t;
          s.insert(at, rep);
          break;
        }
      }
    }
    return s;
  }

 private:
  std::mt19937_64 rng_;
};

struct Tally {
  std::string target;
  long inputs = 0, accepted = 0, rejected = 0, crashes = 0, hangs = 0;
  double max_ms = 0, total_ms = 0;
  std::vector<double> ms;
};

// Runs fn(i) for i in [0, n) in forked children, many inputs per child: before each
// input the child re-arms alarm() and reports back (outcome, milliseconds) through a
// pipe. A child that dies by a signal names the input it was on (the alarm: a hang; any
// other: a crash); the next child resumes after it.
enum class Outcome { kAccepted, kRejected, kCrash, kHang };
struct Result {
  Outcome outcome;
  double ms;
};
template <class Fn>
std::vector<Result> run_isolated(Fn fn, size_t n, int timeout_s) {
  std::vector<Result> out;
  while (out.size() < n) {
    int fds[2];
    if (pipe(fds) != 0) std::abort();
    std::fflush(nullptr);
    const size_t start = out.size();
    const pid_t pid = fork();
    if (pid == 0) {
      close(fds[0]);
      for (size_t i = start; i < n; ++i) {
        alarm(static_cast<unsigned>(timeout_s));
        const auto a = Clock::now();
        Result r{fn(i) ? Outcome::kAccepted : Outcome::kRejected, 0};
        r.ms = std::chrono::duration<double, std::milli>(Clock::now() - a).count();
        if (write(fds[1], &r, sizeof(r)) != sizeof(r)) _exit(3);
      }
      _exit(0);
    }
    close(fds[1]);
    Result r;
    const auto a = Clock::now();
    auto since = a;
    while (read(fds[0], &r, sizeof(r)) == sizeof(r)) {
      out.push_back(r);
      since = Clock::now();
    }
    close(fds[0]);
    int status = 0;
    waitpid(pid, &status, 0);
    if (out.size() < n) {  // died on input out.size(): a signal, or a sanitizer's exit
      const double ms = std::chrono::duration<double, std::milli>(Clock::now() - since).count();
      const bool hang = WIFSIGNALED(status) && WTERMSIG(status) == SIGALRM;
      out.push_back(Result{hang ? Outcome::kHang : Outcome::kCrash, ms});
    }
  }
  return out;
}

// A store whose manifest holds every record kind (as tests/store/manifest_damage_test).
void record(Tally* t, Outcome o, double ms, const std::string& input, const std::string& findings,
            const char* ext) {
  ++t->inputs;
  t->ms.push_back(ms);
  t->total_ms += ms;
  t->max_ms = std::max(t->max_ms, ms);
  if (o == Outcome::kAccepted) ++t->accepted;
  if (o == Outcome::kRejected) ++t->rejected;
  if (o == Outcome::kCrash || o == Outcome::kHang) {
    (o == Outcome::kCrash ? t->crashes : t->hangs)++;
    fs::create_directories(findings);
    const std::string f = findings + "/" + t->target +
                          (o == Outcome::kCrash ? "-crash-" : "-hang-") +
                          std::to_string(t->inputs) + ext;
    test::write_text(f, input);
    std::fprintf(stderr, "hv_fuzz: %s: %s, input saved to %s\n", t->target.c_str(),
                 o == Outcome::kCrash ? "crash" : "hang", f.c_str());
  }
}

void print(const Tally& t) {
  std::vector<double> ms = t.ms;
  std::sort(ms.begin(), ms.end());
  const double p99 = ms.empty() ? 0 : ms[std::min(ms.size() - 1, ms.size() * 99 / 100)];
  std::printf(
      "%-14s inputs %6ld  accepted %6ld  rejected %6ld  crashes %ld  hangs %ld  mean %.2f ms  p99 "
      "%.2f ms  max %.1f ms\n",
      t.target.c_str(), t.inputs, t.accepted, t.rejected, t.crashes, t.hangs,
      t.inputs ? t.total_ms / t.inputs : 0.0, p99, t.max_ms);
}

}  // namespace
}  // namespace hv

int main(int argc, char** argv) {
  using namespace hv;
  CLI::App app{
      "hv_fuzz: mutation fuzzing of hv's job, capture-manifest and store-manifest parsers"};
  std::string target = "all", corpus = std::string(HV_SOURCE_DIR) + "/tests/fuzz/corpus",
              findings = "fuzz-findings";
  long inputs = 2000;
  uint64_t seed = 1;
  int timeout = 5;
  app.add_option("--target", target, "job, capture, store or all")->capture_default_str();
  app.add_option("--inputs", inputs, "Mutated inputs per target")->capture_default_str();
  app.add_option("--seed", seed, "Random seed (runs are deterministic)")->capture_default_str();
  app.add_option("--timeout", timeout, "Seconds one input may take before it counts as a hang")
      ->capture_default_str();
  app.add_option("--corpus", corpus, "Seed folder with job/ and capture/")->capture_default_str();
  app.add_option("--findings", findings, "Where crashing and hanging inputs are saved")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  const std::string scratch = fs::temp_directory_path() / ("hv_fuzz-" + std::to_string(getpid()));
  fs::create_directories(scratch);
  std::vector<Tally> tallies;
  Mutator mut(seed);
  auto load_seeds = [&](const std::string& dir) {
    std::vector<std::string> seeds;
    for (const auto& e : fs::directory_iterator(corpus + "/" + dir))
      seeds.push_back(test::read_text(e.path()));
    std::sort(seeds.begin(), seeds.end());
    return seeds;
  };
  const auto t0 = Clock::now();
  for (const std::string kind : {"job", "capture"}) {
    if (target != "all" && target != kind) continue;
    const std::vector<std::string> seeds = load_seeds(kind);
    Tally t;
    t.target = kind;
    const std::string file = scratch + "/input.toml";
    std::vector<std::string> batch;
    for (long i = 0; i < inputs; ++i) batch.push_back(mut.text(seeds[i % seeds.size()], seeds));
    const auto results = run_isolated(
        [&](size_t i) {
          test::write_text(file, batch[i]);
          if (kind == "job") {
            Job job;
            return parse_job(file, {}, &job).is_ok();
          }
          Capture c;
          return load_capture(file, &c).is_ok();
        },
        batch.size(), timeout);
    for (size_t i = 0; i < results.size(); ++i)
      record(&t, results[i].outcome, results[i].ms, batch[i], findings, ".toml");
    tallies.push_back(t);
  }
  if (target == "all" || target == "store") {
    const std::string path = "/s";
    std::unique_ptr<Env> base = seed_store(path);  // seed_store() is deterministic
    std::vector<std::string> names;
    seed_ok(base->list_dir(path, &names));
    std::string mname, good;
    for (const std::string& n : names) {
      if (n.rfind("MANIFEST-", 0) == 0) mname = n;
    }
    seed_ok(base->read_file(path + "/" + mname, &good));
    ManifestScan scan;
    seed_ok(scan_manifest(mname, good, &scan));
    for (const bool reframe : {false, true}) {
      Tally t;
      t.target = reframe ? "store-replay" : "store-bytes";
      std::vector<std::string> batch;
      for (long i = 0; i < inputs; ++i) {
        std::string input;
        if (reframe) {  // one record's JSON mutated, every checksum valid
          const size_t r = mut.below(scan.records.size());
          for (size_t k = 0; k < scan.records.size(); ++k) {
            const std::string payload(scan.records[k].payload);
            input += frame_manifest_record(k == r ? mut.text(payload, {payload}) : payload);
          }
        } else {
          input = good;
          const int n = 1 + static_cast<int>(mut.below(3));
          for (int k = 0; k < n && !input.empty(); ++k) {
            const size_t at = mut.below(input.size());
            switch (mut.below(3)) {
              case 0:
                input[at] ^= static_cast<char>(1 << mut.below(8));
                break;
              case 1:
                input.resize(at);
                break;
              default:
                input.insert(at, std::string(1 + mut.below(64),
                                             static_cast<char>(mut.below(2) ? 0 : mut.below(256))));
            }
          }
        }
        batch.push_back(std::move(input));
      }
      const auto results = run_isolated(
          [&](size_t i) {
            // Each input starts from the seed store: a writer's open may have rewritten it.
            std::unique_ptr<Env> env = seed_store(path);
            std::unique_ptr<WritableFile> w;
            seed_ok(env->new_writable_file(path + "/" + mname, false, &w));
            seed_ok(w->append(batch[i]));
            seed_ok(w->close());
            std::unique_ptr<Store> s;
            const bool ok = Store::open(env.get(), path, OpenMode::kReadOnly, 1 << 20, &s).is_ok();
            CheckReport rep;
            check_store(env.get(), path, &rep)
                .ignore_error();  // damage is the point: it must not crash
            s.reset();
            std::unique_ptr<Store> wr;
            Store::open(env.get(), path, OpenMode::kWriter, 1 << 20, &wr)
                .ignore_error();  // likewise
            return ok;
          },
          batch.size(), timeout);
      for (size_t i = 0; i < results.size(); ++i) {
        record(&t, results[i].outcome, results[i].ms, batch[i], findings, ".manifest");
      }
      tallies.push_back(t);
    }
  }
  fs::remove_all(scratch);
  long bad = 0;
  for (const Tally& t : tallies) {
    print(t);
    bad += t.crashes + t.hangs;
  }
  std::printf("seed %llu, %.1f s in all; %ld crashes or hangs\n",
              static_cast<unsigned long long>(seed),
              std::chrono::duration<double>(Clock::now() - t0).count(), bad);
  return bad ? 1 : 0;
}
