// Every command in README.md and docs/ runs as written (docs/reliability.md, promise 12).
//
// The rules, for whoever writes docs:
// - A ```sh block is a list of commands: each line (a trailing \ continues it) runs with
//   bash in a scratch folder of its file, in order, and must exit 0. `hv` and `build/hv`
//   are the built binary; `docs/` is the checkout's (read only: nothing may be written
//   into it); the footage a file's commands need is made by this test (below: one
//   fixture per file). The MSR sample's file names are placeholders for
//   ../shared/data/msr_breakdancers_2cam, linked into the folder.
// - In a plain ``` block, a line "$ COMMAND" is a command too, and the lines after it are
//   its output: each must appear in what the command printed, digits aside (numbers
//   differ with the footage; the words may not).
// - A ```toml block with [[step]] tables is a job (a [job] table is added when it has
//   none) and must parse against the operator registry (parse_job: every operator,
//   option, type and range); ```toml capture is a whole capture manifest (load_capture).
//   Any other ```toml block must be TOML.
// - The example jobs in docs/examples parse, and the commands in their header comments
//   (lines "#   hv ..." or "#   cp ...") run as the sh blocks do.
// - `hv serve ...` (or build/hv serve) serves until stopped: it runs in the background
//   until it prints its URL (at most 20 s), is stopped with SIGTERM and must exit 0.
// Two commands are not run here and the test says so: README's ./scripts/test.sh (this
// test's own caller) and ./scripts/demo.sh (the build, then `hv demo`, which the Demo
// tests run).
#include <gtest/gtest.h>
#include <toml++/toml.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <regex>
#include <set>
#include <sstream>

#include "ingest/capture.h"
#include "jobs/job.h"
#include "tests/support/test_support.h"

namespace hv {
namespace {

namespace fs = std::filesystem;

struct Block {
  std::string file;
  int line = 0;      // of the opening fence
  std::string info;  // "sh", "toml", "toml capture", ""
  std::vector<std::string> lines;
};

std::vector<Block> blocks_of(const std::string& path, const std::string& name) {
  std::vector<Block> out;
  std::ifstream in(path);
  std::string line;
  bool open = false;
  for (int n = 1; std::getline(in, line); ++n) {
    if (line.rfind("```", 0) == 0) {
      if (!open) {
        out.push_back(Block{name, n, line.substr(3), {}});
      }
      open = !open;
      continue;
    }
    if (open) out.back().lines.push_back(line);
  }
  EXPECT_FALSE(open) << name << ": a fence is not closed";
  return out;
}

// Commands of a sh block: logical lines, continuations joined, blank and comment-only
// lines left out.
std::vector<std::pair<int, std::string>> commands_of(const Block& b) {
  std::vector<std::pair<int, std::string>> out;
  std::string cur;
  int at = 0;
  for (size_t i = 0; i < b.lines.size(); ++i) {
    const std::string& l = b.lines[i];
    if (cur.empty()) {
      const size_t first = l.find_first_not_of(' ');
      if (first == std::string::npos || l[first] == '#') continue;
      at = b.line + 1 + static_cast<int>(i);
    }
    cur += l;
    if (!cur.empty() && cur.back() == '\\') {
      cur += "\n";
      continue;
    }
    out.emplace_back(at, cur);
    cur.clear();
  }
  return out;
}

// A line with every run of digits as '#', and spaces squeezed: what must match.
std::string shape(const std::string& s) {
  std::string a = std::regex_replace(s, std::regex("[0-9]+"), "#");
  a = std::regex_replace(a, std::regex("#(\\.#)+"), "#");
  a = std::regex_replace(a, std::regex("\\s+"), " ");
  return a;
}

class DocsCommands : public ::testing::Test {
 protected:
  test::ScratchDir d_{"docs"};
  const std::string src_ = HV_SOURCE_DIR;
  int commands_run_ = 0, blocks_parsed_ = 0;

  // The files a doc's commands run among: the binary as hv and build/hv, the docs, the
  // MSR sample's names.
  std::string folder_for(const std::string& doc) {
    std::string tag = doc;
    std::replace(tag.begin(), tag.end(), '/', '_');
    const std::string dir = d_ / tag;
    fs::create_directories(dir + "/build");
    fs::create_directories(dir + "/bin");
    fs::create_symlink(HV_BINARY, dir + "/build/hv");
    fs::create_symlink(HV_BINARY, dir + "/bin/hv");
    fs::create_directory_symlink(src_ + "/docs", dir + "/docs");
    const std::string msr = test::shared_data() + "/msr_breakdancers_2cam";
    fs::create_symlink(msr + "/calibParams-breakdancers-cam0-cam1.txt",
                       dir + "/calibParams-breakdancers-cam0-cam1.txt");
    fs::create_directory_symlink(msr + "/cam0", dir + "/cam0");
    fs::create_directory_symlink(msr + "/cam1", dir + "/cam1");
    return dir;
  }

  test::RunResult shell(const std::string& dir, const std::string& command) {
    const std::string script = dir + "/.cmd.sh";
    test::write_text(script, "set -e\ncd '" + dir + "'\nexport PATH='" + dir + "/bin':\"$PATH\"\n" +
                                 command + "\n");
    return test::run_command("bash '" + script + "'");
  }

  void run(const std::string& dir, const std::string& where, const std::string& command,
           const std::vector<std::string>& expected = {}) {
    for (const char* skipped : {"./scripts/test.sh", "./scripts/demo.sh"}) {
      if (command.find(skipped) != std::string::npos) {
        std::printf(
            "[ skipped  ] %s: %s (test.sh runs this test; demo.sh is the build and hv demo, which "
            "the "
            "Demo tests run)\n",
            where.c_str(), skipped);
        return;
      }
    }
    std::string cmd = command;
    if (cmd.rfind("hv serve ", 0) == 0 ||
        cmd.rfind("build/hv serve ", 0) == 0) {  // serves until stopped
      cmd = "log=$(mktemp)\n{ exec " + cmd +
            "\n} > \"$log\" 2>&1 & pid=$!\n"  // a trailing # comment ends at the newline
            "for i in $(seq 200); do grep -q 'token=' \"$log\" && break; kill -0 $pid 2>/dev/null "
            "|| break; sleep 0.1; done\n"
            "kill -TERM $pid 2>/dev/null || true; rc=0; wait $pid || rc=$?; cat \"$log\"; grep -q "
            "'token=' \"$log\"; exit $rc";
    }
    const test::RunResult r = shell(dir, cmd);
    ++commands_run_;
    EXPECT_EQ(r.exit_code, 0) << where << ": `" << command << "` failed:\n"
                              << r.output.substr(0, 4000);
    const std::string got = shape(r.output);
    for (const std::string& want : expected) {
      EXPECT_NE(got.find(shape(want)), std::string::npos)
          << where << ": `" << command << "` did not print, digits aside:\n  " << want
          << "\nit printed:\n"
          << r.output.substr(0, 4000);
    }
  }

  void check_toml(const Block& b) {
    std::string text;
    for (const std::string& l : b.lines) text += l + "\n";
    const std::string where = b.file + ":" + std::to_string(b.line);
    ++blocks_parsed_;
    if (b.info == "toml capture") {
      const std::string path = d_ / "capture-block.toml";
      test::write_text(path, text);
      Capture c;
      const Status s = load_capture(path, &c);
      EXPECT_TRUE(s.is_ok()) << where << ": the capture manifest does not load: " << s.to_string();
      return;
    }
    if (text.find("[[step]]") != std::string::npos || text.find("[job]") != std::string::npos) {
      if (text.find("[job]") == std::string::npos) text = "[job]\nstore = \"doc.hv\"\n\n" + text;
      const std::string path = d_ / "job-block.toml";
      test::write_text(path, text);
      Job job;
      std::map<std::string, std::string>
          vars;  // those the block uses (hv refuses a --set it does not)
      for (const char* v : {"out", "store"}) {
        if (text.find("${" + std::string(v) + "}") != std::string::npos) vars[v] = "doc";
      }
      const Status s = parse_job(path, vars, &job);
      EXPECT_TRUE(s.is_ok()) << where << ": the job does not parse: " << s.to_string() << "\n"
                             << text;
      return;
    }
    try {
      (void)toml::parse(text);
    } catch (const toml::parse_error& e) {
      ADD_FAILURE() << where << ": not TOML: " << e.description();
    }
  }

  // Runs a doc's sh blocks and transcripts in its folder, and checks its TOML blocks.
  void run_doc(const std::string& doc,
               const std::function<void(const std::string&)>& fixture = nullptr) {
    const std::vector<Block> blocks = blocks_of(src_ + "/" + doc, doc);
    bool runs = false;
    for (const Block& b : blocks) {
      runs = runs || b.info == "sh";
      for (const std::string& l : b.lines) runs = runs || (b.info.empty() && l.rfind("$ ", 0) == 0);
    }
    const std::string dir = runs ? folder_for(doc) : "";
    if (runs && fixture) fixture(dir);
    for (const Block& b : blocks) {
      if (b.info == "sh") {
        for (const auto& [line, cmd] : commands_of(b))
          run(dir, doc + ":" + std::to_string(line), cmd);
      } else if (b.info.rfind("toml", 0) == 0) {
        check_toml(b);
      } else if (b.info.empty()) {
        // A transcript: "$ command", then what it prints.
        for (size_t i = 0; i < b.lines.size(); ++i) {
          if (b.lines[i].rfind("$ ", 0) != 0) continue;
          std::vector<std::string> expected;
          for (size_t k = i + 1; k < b.lines.size() && b.lines[k].rfind("$ ", 0) != 0; ++k) {
            if (b.lines[k].find("...") == std::string::npos) expected.push_back(b.lines[k]);
          }
          run(dir, doc + ":" + std::to_string(b.line + 1 + static_cast<int>(i)),
              b.lines[i].substr(2), expected);
        }
      }
    }
  }

  // A small synthetic store at DIR/NAME (2 cameras, 64 x 48, 6 frames).
  void small_store(const std::string& dir, const std::string& name) {
    ASSERT_EQ(shell(dir, "hv synth -q --cameras 2 --width 64 --height 48 --frames 6 " + name +
                             "-capture && "
                             "hv ingest -q " +
                             name + "-capture/capture.toml " + name)
                  .exit_code,
              0);
  }

  std::set<std::string> docs_files() const {
    std::set<std::string> out;
    for (const auto& e : fs::recursive_directory_iterator(src_ + "/docs"))
      out.insert(e.path().string());
    return out;
  }
};

TEST_F(DocsCommands, EveryBlockOfReadmeAndDocsRunsOrParses) {
  const std::set<std::string> before = docs_files();
  run_doc("README.md");
  // The editing examples' transcripts: a store with three versions (ingest, a select, a
  // clone) made by a job.toml, and a render.toml.
  run_doc("docs/editing.md", [&](const std::string& dir) {
    small_store(dir, "scene.hv");
    test::write_text(
        dir + "/job.toml",
        "[job]\nstore = \"scene.hv\"\n\n[[step]]\nop = \"ops.select\"\nname = \"fig\"\ntool = "
        "\"spheres\"\n"
        "radius = 0.45\nspheres = [-1.1, 1.0, -0.6, 0]\n\n[[step]]\nop = \"edit.clone\"\n"
        "selection = \"fig\"\nselect_as = \"twin\"\ntime_shift = 2\n");
    ASSERT_EQ(shell(dir, "hv run -q job.toml").exit_code, 0);
    test::write_text(dir + "/render.toml",
                     "[job]\nstore = \"scene.hv\"\n\n[[step]]\nop = \"ops.slice\"\n\n"
                     "[[step]]\nop = \"render.splat\"\ncamera = \"cam0\"\n"
                     "output = \"renders/f-{frame}\"\n");
  });
  run_doc("docs/farm.md", [&](const std::string& dir) {
    small_store(dir, "shot.hv");
    fs::copy_file(src_ + "/docs/examples/render.toml", dir + "/render.toml");
    fs::remove(dir + "/build/hv");
    fs::remove(dir + "/build");
    fs::create_directory_symlink(HV_BUILD_DIR, dir + "/build");  // `cmake --install build`
  });
  run_doc("docs/serve.md", [&](const std::string& dir) { small_store(dir, "scene.hv"); });
  for (const char* doc :
       {"docs/architecture.md", "docs/cli.md", "docs/compositing.md", "docs/dependencies.md",
        "docs/ingest.md", "docs/reliability.md", "docs/rendering.md", "docs/selection.md",
        "docs/synth.md", "docs/PERFORMANCE.md", "docs/format/capture.md", "docs/format/job.md",
        "docs/format/operators.md", "docs/format/store.md"}) {
    run_doc(doc);
  }
  // Every doc is covered: a new one must be added above.
  std::set<std::string> covered = {"README.md",
                                   "docs/editing.md",
                                   "docs/farm.md",
                                   "docs/architecture.md",
                                   "docs/cli.md",
                                   "docs/compositing.md",
                                   "docs/dependencies.md",
                                   "docs/ingest.md",
                                   "docs/serve.md",
                                   "docs/reliability.md",
                                   "docs/rendering.md",
                                   "docs/selection.md",
                                   "docs/synth.md",
                                   "docs/PERFORMANCE.md",
                                   "docs/format/capture.md",
                                   "docs/format/job.md",
                                   "docs/format/operators.md",
                                   "docs/format/store.md"};
  for (const auto& e : fs::recursive_directory_iterator(src_ + "/docs")) {
    if (e.path().extension() != ".md") continue;
    const std::string rel = fs::relative(e.path(), src_).string();
    EXPECT_TRUE(covered.count(rel)) << rel << " is not run by this test";
  }
  EXPECT_EQ(docs_files(), before) << "a documented command wrote into docs/";
  std::printf("[ figures  ] %d documented commands run, %d TOML blocks parsed\n", commands_run_,
              blocks_parsed_);
  EXPECT_GE(commands_run_, 25);
}

// The example jobs parse with the variables their headers name, and the commands in their
// headers run as written, from a fresh folder.
TEST_F(DocsCommands, TheExampleJobsParseAndTheirHeadersRun) {
  const std::set<std::string> before = docs_files();
  const std::string dir = folder_for("examples");
  std::vector<fs::path> examples;
  for (const auto& e : fs::directory_iterator(src_ + "/docs/examples")) {
    if (e.path().extension() == ".toml") examples.push_back(e.path());
  }
  std::sort(examples.begin(), examples.end());
  for (const fs::path& path : examples) {
    const fs::directory_entry e(path);
    const std::string name = e.path().filename().string();
    Job job;
    std::map<std::string, std::string> vars;
    const std::string text = test::read_text(e.path().string());
    for (const char* v : {"store", "room", "props", "out"}) {
      if (text.find("${" + std::string(v) + "}") != std::string::npos)
        vars[v] = std::string(v) + ".hv";
    }
    const Status s = parse_job(e.path().string(), vars, &job);
    EXPECT_TRUE(s.is_ok()) << name << ": " << s.to_string();
    // "#   command" lines; a trailing \ continues onto the next "#" line.
    std::ifstream in(e.path());
    std::string line, cur;
    int at = 0;
    for (int n = 1; std::getline(in, line); ++n) {
      if (line.rfind("#   ", 0) != 0) {
        if (!cur.empty())
          ADD_FAILURE() << name << ":" << at << ": a continued command runs off its comment";
        cur.clear();
        continue;
      }
      std::string text = line.substr(4);
      const size_t lead = text.find_first_not_of(' ');
      text = lead == std::string::npos ? "" : text.substr(lead);
      if (cur.empty() && !(text.rfind("hv ", 0) == 0 || text.rfind("cp ", 0) == 0)) continue;
      if (cur.empty()) at = n;
      cur += (cur.empty() ? "" : " ") + text;
      if (!cur.empty() && cur.back() == '\\') {
        cur.pop_back();
        continue;
      }
      run(dir, name + ":" + std::to_string(at), cur);
      cur.clear();
    }
  }
  EXPECT_GT(commands_run_, 4);
  EXPECT_EQ(docs_files(), before) << "an example's command wrote into docs/";
}

}  // namespace
}  // namespace hv
