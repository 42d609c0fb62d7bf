#pragma once
// Helpers shared by hv's tests: scratch folders, running the hv binary, store digests.

#include <string>
#include <utility>
#include <vector>

#include "store/store.h"

namespace hv::test {

// A fresh, empty folder under $TMPDIR (or /tmp), removed when the object dies.
class ScratchDir {
 public:
  explicit ScratchDir(const std::string& tag);
  ~ScratchDir();
  const std::string& path() const { return path_; }
  std::string operator/(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

struct RunResult {
  int exit_code = -1;  // -signal if killed
  std::string output;  // stdout + stderr
};
// Runs the hv binary with `args` (shell-quoted by the caller) and waits.
RunResult run_hv(const std::string& args);
// Runs a shell command line (sbatch, squeue, ffprobe ...) and waits.
RunResult run_command(const std::string& command);
// Starts the hv binary with `args` in the background (stdout and stderr to /dev/null);
// returns its pid (wait for it with waitpid).
int spawn_hv(const std::vector<std::string>& args);

// A digest of every visible tile's decoded content, in key order: equal digests mean
// bit-identical stores (whatever the segment layout). `version`: that earlier version
// (0: the latest).
std::string store_digest(const std::string& path, Env* env = Env::posix(), uint64_t version = 0);
// Tiles and hypersurfels visible in a store, via the library.
uint64_t store_hypersurfels(const std::string& path);

// A digest of every file directly in `dir` (names and bytes) and their count, e.g.
// "1234 (6 files)": equal digests, identical outputs.
std::string folder_digest(const std::string& dir);

std::string read_text(const std::string& path);
void write_text(const std::string& path, const std::string& text);

// An OpenColorIO config for tests: linear Rec.709 (lin_rec709, its scene_linear role),
// one display "sRGB" with `views` ({name, colour space}), and the colour spaces `spaces`
// ({name, its transform line}, e.g. {"gamma22", "to_scene_reference: !<ExponentTransform>
// {value: 2.2}"}); kOcioSrgbCurve is the sRGB curve's line.
std::string ocio_config(const std::vector<std::pair<std::string, std::string>>& views,
                        const std::vector<std::pair<std::string, std::string>>& spaces);
inline constexpr const char* kOcioSrgbCurve =
    "from_scene_reference: !<ExponentWithLinearTransform> {gamma: 2.4, offset: 0.055, direction: "
    "inverse}";
std::string shared_data();  // ../shared/data of the checkout

}  // namespace hv::test
