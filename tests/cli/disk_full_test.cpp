// A really full disk (docs/reliability.md): hv ingest, an edit job and a render job run
// by the hv binary onto a tmpfs with less room than they need (a private mount in a
// user namespace, `unshare -rm`, so no root and no clean-up are needed). Each stops with
// exit 3 and one line naming the file and "No space left on device"; the store checks
// clean and reads as before; no torn output is left; after space is freed, --resume
// finishes with the store and frames of a run that had room, bit for bit.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <sstream>
#include <string>

#include "tests/support/synth_store.h"
#include "tests/support/test_support.h"

namespace hv {
namespace {

namespace fs = std::filesystem;

uint64_t bytes_under(const std::string& dir) {
  uint64_t n = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) n += (e.file_size() + 4095) / 4096 * 4096;  // tmpfs holds whole pages
  }
  return n;
}

std::string edit_job(const std::string& store) {
  return "[job]\nstore = \"" + store +
         "\"\n\n"
         "[[step]]\nop = \"ops.select\"\nname = \"fig\"\ntool = \"spheres\"\nradius = 0.45\n"
         "spheres = [-1.1, 1.0, -0.6, 0, -1.0, 1.0, -0.6, 4]\n\n"
         "[[step]]\nop = \"edit.clone\"\nselection = \"fig\"\nselect_as = \"twin\"\ntime_shift = "
         "2\n"
         "translate = [0.5, 0, 0]\n";
}

std::string render_job(const std::string& store, const std::string& out) {
  return "[job]\nstore = \"" + store +
         "\"\n\n[[step]]\nop = \"ops.slice\"\n\n"
         "[[step]]\nop = \"render.splat\"\ncamera = \"orbit\"\nwidth = 160\nheight = 120\n"
         "output = \"" +
         out + "/f-{frame:03}\"\n";
}

std::map<std::string, std::string> read_results(const std::string& path) {
  std::map<std::string, std::string> out;
  std::istringstream in(test::read_text(path));
  for (std::string line; std::getline(in, line);) {
    const size_t sp = line.find(' ');
    if (sp != std::string::npos) out[line.substr(0, sp)] = line.substr(sp + 1);
  }
  return out;
}

TEST(DiskFull, IngestEditAndRenderStopCleanlyAndResumeOnceThereIsRoom) {
  if (test::run_command("unshare -rm true").exit_code != 0) {
    GTEST_SKIP() << "unshare -rm (a private tmpfs mount) is not available here";
  }
  test::ScratchDir d("diskfull");
  Capture cap;
  ASSERT_TRUE(synthesise(test::synth_options(2, 160, 120, 8), d / "cap", &cap).is_ok());

  // The runs with room: the reference.
  test::RunResult r = test::run_hv("ingest -q " + cap.path + " " + d / "ref");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string ingested = test::store_digest(d / "ref");
  const uint64_t store_bytes = bytes_under(d / "ref");
  fs::copy(d / "ref", d / "edited", fs::copy_options::recursive);
  test::write_text(d / "edit-ref.toml", edit_job(d / "edited"));
  r = test::run_hv("run -q " + d / "edit-ref.toml");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string edited = test::store_digest(d / "edited");
  const uint64_t edit_bytes = bytes_under(d / "edited") - store_bytes;
  fs::create_directories(d / "frames-ref");
  test::write_text(d / "render-ref.toml", render_job(d / "ref", d / "frames-ref"));
  r = test::run_hv("run -q " + d / "render-ref.toml");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string frames = test::folder_digest(d / "frames-ref");
  const uint64_t frame_bytes = bytes_under(d / "frames-ref");

  // The same on a full tmpfs: a filler leaves half of what each run needs, is removed,
  // and the run is resumed. Results are copied out before the mount goes away.
  const std::string disk = d / "disk", res = d / "results.txt";
  fs::create_directories(disk);
  fs::create_directories(d / "out");
  test::write_text(d / "edit.toml", edit_job(disk + "/edit"));
  test::write_text(d / "render.toml", render_job(d / "ref", disk + "/frames"));
  const std::string hv = HV_BINARY;
  const std::string script =
      "set -u\n"
      "mount -t tmpfs -o size=64m tmpfs '" +
      disk +
      "' || exit 97\n"
      "fill() { avail=$(df --output=avail -B1 '" +
      disk +
      "' | tail -1); "
      "head -c $((avail - $1)) /dev/zero > '" +
      disk +
      "/filler' 2>/dev/null; true; }\n"
      "note() { echo \"$1 $2\" >> '" +
      res +
      "'; }\n"
      "run() { key=$1; shift; out=$(\"$@\" 2>&1); rc=$?; note $key.rc $rc; "
      "note $key.out \"$(echo \"$out\" | tr '\\n' '|')\"; }\n"
      // ingest
      "fill " +
      std::to_string(store_bytes / 2) +
      "\n"
      "run ingest '" +
      hv + "' ingest -q '" + cap.path + "' '" + disk +
      "/ingest'\n"
      "run ingest-check '" +
      hv + "' check '" + disk +
      "/ingest'\n"
      "rm -f '" +
      disk +
      "/filler'\n"
      "run ingest-resume '" +
      hv + "' ingest -q --resume '" + cap.path + "' '" + disk +
      "/ingest'\n"
      "cp -r '" +
      disk + "/ingest' '" + d.path() +
      "/out/ingest'\n"
      // edit job
      "rm -rf '" +
      disk +
      "/ingest'\n"
      "cp -r '" +
      d.path() + "/ref' '" + disk +
      "/edit'\n"
      "fill " +
      std::to_string(edit_bytes / 2) +
      "\n"
      "run edit '" +
      hv + "' run -q '" + d.path() +
      "/edit.toml'\n"
      "run edit-check '" +
      hv + "' check '" + disk +
      "/edit'\n"
      "cp -r '" +
      disk + "/edit' '" + d.path() +
      "/out/edit-failed'\n"
      "rm -f '" +
      disk +
      "/filler'\n"
      "run edit-resume '" +
      hv + "' run -q --resume '" + d.path() +
      "/edit.toml'\n"
      "cp -r '" +
      disk + "/edit' '" + d.path() +
      "/out/edit'\n"
      // render job: the store on the real disk, frames onto the full one
      "rm -rf '" +
      disk +
      "/edit'\n"
      "mkdir '" +
      disk +
      "/frames'\n"
      "fill " +
      std::to_string(frame_bytes / 2) +
      "\n"
      "run render '" +
      hv + "' run -q '" + d.path() +
      "/render.toml'\n"
      "cp -r '" +
      disk + "/frames' '" + d.path() +
      "/out/frames-failed'\n"
      "rm -f '" +
      disk +
      "/filler'\n"
      "run render-resume '" +
      hv + "' run -q --resume '" + d.path() +
      "/render.toml'\n"
      "cp -r '" +
      disk + "/frames' '" + d.path() + "/out/frames'\n";
  test::write_text(d / "full.sh", script);
  r = test::run_command("unshare -rm bash '" + d / "full.sh" + "'");
  if (r.exit_code == 97)
    GTEST_SKIP() << "cannot mount a tmpfs in a user namespace here: " << r.output;
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::map<std::string, std::string> got = read_results(res);

  for (const char* run : {"ingest", "edit", "render"}) {
    const std::string key = run;
    EXPECT_EQ(got[key + ".rc"], "3") << run << ": " << got[key + ".out"];
    const std::string out = got[key + ".out"];
    EXPECT_NE(out.find("No space left on device"), std::string::npos) << run << ": " << out;
    EXPECT_EQ(out.find('|'), out.size() - 1) << run << ": not one line: " << out;
    EXPECT_EQ(out.rfind("hv ", 0), 0u) << run << ": " << out;
    // A full disk is not a fault of the job file: no option is named (docs/reliability.md, 9).
    EXPECT_EQ(out.find("option '"), std::string::npos) << run << ": " << out;
    EXPECT_EQ(got[key + "-resume.rc"], "0") << run << " --resume: " << got[key + "-resume.out"];
    std::printf("[ figures  ] %s on a full disk: exit %s: %s\n", run, got[key + ".rc"].c_str(),
                out.c_str());
  }
  // What the failed runs left: a store that checks clean and reads as before; whole frames only.
  EXPECT_TRUE(got["ingest-check.rc"] == "0" ||
              got["ingest-check.out"].find("no store") != std::string::npos)
      << got["ingest-check.out"];
  EXPECT_EQ(got["edit-check.rc"], "0") << got["edit-check.out"];
  EXPECT_EQ(test::store_digest(d / "out/edit-failed"), ingested);
  int whole = 0;
  for (const auto& e : fs::directory_iterator(d / "out/frames-failed")) {
    const std::string name = e.path().filename();
    ASSERT_TRUE(fs::exists(d / ("frames-ref/" + name))) << "left " << name;
    EXPECT_TRUE(test::read_text(e.path()) == test::read_text(d / ("frames-ref/" + name)))
        << "torn " << name;
    ++whole;
  }
  // And after --resume: bit-identical to the runs that had room.
  EXPECT_EQ(test::store_digest(d / "out/ingest"), ingested);
  EXPECT_EQ(test::store_digest(d / "out/edit"), edited);
  EXPECT_EQ(test::folder_digest(d / "out/frames"), frames);
  std::printf(
      "[ figures  ] room left: ingest %llu of %llu bytes, edit %llu of %llu, render %llu of %llu "
      "(%d whole frames kept)\n",
      static_cast<unsigned long long>(store_bytes / 2),
      static_cast<unsigned long long>(store_bytes), static_cast<unsigned long long>(edit_bytes / 2),
      static_cast<unsigned long long>(edit_bytes), static_cast<unsigned long long>(frame_bytes / 2),
      static_cast<unsigned long long>(frame_bytes), whole);
}

}  // namespace
}  // namespace hv
