#include "tests/support/test_support.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

extern char** environ;

namespace hv::test {

ScratchDir::ScratchDir(const std::string& tag) {
  const char* tmp = std::getenv("TMPDIR");
  std::string base = (tmp && *tmp) ? tmp : "/tmp";
  std::string templ = base + "/hv-test-" + tag + "-XXXXXX";
  std::vector<char> buf(templ.begin(), templ.end());
  buf.push_back('\0');
  if (!::mkdtemp(buf.data())) std::abort();
  path_ = buf.data();
}

ScratchDir::~ScratchDir() {
  std::error_code ec;
  if (!std::getenv("HV_KEEP_TEST_FILES")) std::filesystem::remove_all(path_, ec);
}

RunResult run_hv(const std::string& args) {
  return run_command(std::string(HV_BINARY) + " " + args);
}

RunResult run_command(const std::string& command) {
  RunResult r;
  const std::string cmd = command + " 2>&1";
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof(buf), p)) > 0) r.output.append(buf, n);
  const int st = ::pclose(p);
  if (WIFEXITED(st)) {
    r.exit_code = WEXITSTATUS(st);
  } else if (WIFSIGNALED(st)) {
    r.exit_code = -WTERMSIG(st);
  }
  return r;
}

int spawn_hv(const std::vector<std::string>& args) {
  std::string bin = HV_BINARY;
  std::vector<std::string> copy = args;
  std::vector<char*> argv{bin.data()};
  for (std::string& a : copy) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
  pid_t pid = -1;
  if (posix_spawn(&pid, bin.c_str(), &fa, nullptr, argv.data(), environ) != 0) pid = -1;
  posix_spawn_file_actions_destroy(&fa);
  return pid;
}

std::string store_digest(const std::string& path, Env* env, uint64_t version) {
  std::unique_ptr<Store> store;
  Status s = version ? Store::open_version(env, path, version, 64 << 20, &store)
                     : Store::open(env, path, OpenMode::kReadOnly, 64 << 20, &store);
  if (!s.is_ok()) return "error: " + s.to_string();
  uint64_t h = 1469598103934665603ull;
  auto eat = [&](const void* p, size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
  };
  uint64_t count = 0;
  for (const TileKey& k : store->tile_keys()) {
    TileCache::Handle hd;
    s = store->read_tile(k, &hd);
    if (!s.is_ok()) return "error: " + s.to_string();
    eat(&k, sizeof(k));
    eat(hd.tile().surfels.data(), hd.tile().surfels.size() * sizeof(Hypersurfel));
    count += hd.tile().surfels.size();
  }
  const StoreSummary sum = store->summary();
  for (int32_t f : sum.frames) eat(&f, sizeof(f));
  std::ostringstream o;
  o << std::hex << h << "/" << std::dec << count << " surfels/" << sum.frames.size() << " frames";
  return o.str();
}

uint64_t store_hypersurfels(const std::string& path) {
  std::unique_ptr<Store> store;
  if (!Store::open(Env::posix(), path, OpenMode::kReadOnly, 1 << 20, &store).is_ok()) return 0;
  return store->summary().hypersurfels;
}

std::string read_text(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f << text;
}

std::string shared_data() { return HV_SHARED_DATA; }

std::string folder_digest(const std::string& dir) {
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir)) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  std::string all;
  for (const auto& f : files) all += f.filename().string() + ":" + read_text(f.string()) + "|";
  return std::to_string(std::hash<std::string>{}(all)) + " (" + std::to_string(files.size()) +
         " files)";
}

std::string ocio_config(const std::vector<std::pair<std::string, std::string>>& views,
                        const std::vector<std::pair<std::string, std::string>>& spaces) {
  std::string c =
      "ocio_profile_version: 2\nenvironment: {}\nsearch_path: \"\"\nroles:\n  default: lin_rec709\n"
      "  scene_linear: lin_rec709\ndisplays:\n  sRGB:\n";
  for (const auto& [name, space] : views)
    c += "    - !<View> {name: " + name + ", colorspace: " + space + "}\n";
  c += "colorspaces:\n  - !<ColorSpace>\n    name: lin_rec709\n";
  for (const auto& [name, transform] : spaces)
    c += "  - !<ColorSpace>\n    name: " + name + "\n    " + transform + "\n";
  return c;
}

}  // namespace hv::test
