// Store history from the command line: a job reads an earlier version (--version N),
// hv revert undoes to it (as a new version), hv compact frees what only dropped versions
// used, and every version left reads and renders as before; hv log and hv info say so.
// The edited store renders the same in two shards as in one.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "store/version.h"
#include "tests/support/synth_store.h"
#include "tests/support/test_support.h"

namespace hv {
namespace {

using json = nlohmann::json;

uint64_t segment_bytes(const std::string& dir) {
  uint64_t n = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path().extension() == ".hvseg") n += e.file_size();
  }
  return n;
}

std::string render_job(const std::string& store, const std::string& out) {
  return "[job]\nstore = \"" + store +
         "\"\n\n[[step]]\nop = \"ops.slice\"\n\n"
         "[[step]]\nop = \"render.splat\"\ncamera = \"orbit\"\nwidth = 64\nheight = 48\nexr = "
         "false\n"
         "output = \"" +
         out + "/f-{frame:03}\"\n";
}

TEST(StoreVersionsCli, ReadRevertCompactRoundTrip) {
  test::ScratchDir d("versions");
  const SynthOptions o = test::synth_options(2, 96, 72, 6);
  test::SynthStore base(o);
  const std::string store = d / "s";
  std::filesystem::copy(base.store, store, std::filesystem::copy_options::recursive);
  const std::string v1 = test::store_digest(store);

  // Versions 2 (select) and 3 (delete the figure, which walks from x = -1.1 at 0.55 m/s).
  std::string spheres;
  for (int f = 0; f < o.frames; ++f) {
    spheres += (f ? ", " : "") + std::to_string(-1.1 + 0.55 * f / o.fps) + ", 1.0, -0.6, " +
               std::to_string(f);
  }
  test::write_text(
      d / "edit.toml",
      "[job]\nstore = \"" + store +
          "\"\n\n"
          "[[step]]\nop = \"ops.select\"\nname = \"fig\"\ntool = \"spheres\"\nradius = 0.45\n"
          "spheres = [" +
          spheres +
          "]\n\n"
          "[[step]]\nop = \"edit.delete\"\nselection = \"fig\"\n");
  test::RunResult r = test::run_hv("run -q " + d / "edit.toml");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string v3 = test::store_digest(store);
  ASSERT_NE(v3, v1) << "the delete must change the store";
  EXPECT_EQ(test::store_digest(store, Env::posix(), 1), v1) << "version 1 reads as it was ingested";

  // A job reads version 1 and renders what the untouched copy renders.
  for (const char* name : {"old", "copy", "latest"}) std::filesystem::create_directories(d / name);
  test::write_text(d / "old.toml", render_job(store, d / "old"));
  test::write_text(d / "copy.toml", render_job(base.store, d / "copy"));
  test::write_text(d / "latest.toml", render_job(store, d / "latest"));
  ASSERT_EQ((r = test::run_hv("run -q --version 1 " + d / "old.toml")).exit_code, 0) << r.output;
  ASSERT_EQ((r = test::run_hv("run -q " + d / "copy.toml")).exit_code, 0) << r.output;
  ASSERT_EQ((r = test::run_hv("run -q " + d / "latest.toml")).exit_code, 0) << r.output;
  EXPECT_EQ(test::folder_digest(d / "old"), test::folder_digest(d / "copy"));
  EXPECT_NE(test::folder_digest(d / "latest"), test::folder_digest(d / "copy"));
  // The edited store rendered in two shards gives the unsharded frames.
  std::filesystem::create_directories(d / "sharded");
  test::write_text(d / "sharded.toml", render_job(store, d / "sharded"));
  for (const char* shard : {"0/2", "1/2"}) {
    ASSERT_EQ((r = test::run_hv(std::string("run -q --shard ") + shard + " " + d / "sharded.toml"))
                  .exit_code,
              0)
        << r.output;
  }
  EXPECT_EQ(test::folder_digest(d / "sharded"), test::folder_digest(d / "latest"));

  // A job that writes the store refuses --version, naming the step and the way out.
  r = test::run_hv("run -q --version 1 " + d / "edit.toml");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("step 1 (ops.select) writes the store"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("hv revert"), std::string::npos) << r.output;
  EXPECT_EQ(test::store_digest(store), v3) << "the refused job changed nothing";

  // hv revert 1: version 4 reads as version 1; reverting to 3 is the undo.
  r = test::run_hv("revert --json " + store + " 1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(json::parse(r.output).at("version").get<int>(), 4);
  EXPECT_EQ(test::store_digest(store), v1);
  ASSERT_EQ((r = test::run_hv("revert " + store + " 3")).exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("version 5 reads as version 3"), std::string::npos) << r.output;
  EXPECT_EQ(test::store_digest(store), v3);
  r = test::run_hv("revert " + store + " 9");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("no version 9 (versions 1 to 5 are readable"), std::string::npos)
      << r.output;

  // hv info tells the history bytes; hv compact --keep 2 frees them all (versions 4 and
  // 5 read as 1 and 3, so they keep the ingest's and the delete's segments).
  r = test::run_hv("info --json " + store);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const uint64_t history = json::parse(r.output).at("history_bytes").get<uint64_t>();
  EXPECT_GT(history, 0u) << "the select rewrote every tile";
  const uint64_t before = segment_bytes(store);
  // --dry-run says what compact will free and changes nothing. What only the dropped
  // versions read: the blocks of version 2 (the select's rewritten tiles) in segments
  // that neither version 1 nor 3 (read by 4 and 5) names.
  uint64_t v2_samples = 0;
  {
    std::unique_ptr<Store> s;
    ASSERT_TRUE(Store::open_with_history(Env::posix(), store, 1 << 20, &s).is_ok());
    Version v[4];
    for (int n = 1; n <= 3; ++n) ASSERT_TRUE(s->version_at(n, &v[n]).is_ok());
    const std::set<uint64_t> s1 = v[1].segments(), s3 = v[3].segments();
    for (size_t i = 0; i < v[2].tiles.size(); ++i) {
      for (const TileBlock& b : v[2].tiles.meta(i).blocks) {
        if (!s1.count(b.segment) && !s3.count(b.segment)) v2_samples += b.count;
      }
    }
  }
  ASSERT_GT(v2_samples, 1000u);
  const std::string files_before = test::folder_digest(store);
  r = test::run_hv("compact --dry-run --json --keep 2 " + store);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json dry = json::parse(r.output);
  EXPECT_TRUE(dry.at("dry_run").get<bool>());
  EXPECT_EQ(dry.at("samples_freed").get<uint64_t>(), v2_samples);
  EXPECT_EQ(dry.at("versions_dropped").get<int>(), 3);
  r = test::run_hv("compact --dry-run --keep 2 " + store);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find(
                "versions 1 to 3 would be dropped, versions 4 to 5 kept; 1 segment to remove (" +
                std::to_string(v2_samples) + " samples only they read)"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("--dry-run changed nothing"), std::string::npos) << r.output;
  EXPECT_EQ(test::folder_digest(store), files_before) << "a dry run changed the store's files";
  r = test::run_hv("compact --keep 0 " + store);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_LT(r.output.size(), 300u) << r.output;
  EXPECT_EQ(test::folder_digest(store), files_before);

  r = test::run_hv("compact --json --keep 2 " + store);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json rep = json::parse(r.output);
  for (const char* k :
       {"oldest_after", "segments_removed", "bytes_freed", "samples_freed", "versions_dropped"}) {
    EXPECT_EQ(rep.at(k), dry.at(k)) << k << ": the dry run said otherwise";
  }
  EXPECT_EQ(rep.at("oldest_after").get<int>(), 4);
  EXPECT_GT(rep.at("bytes_freed").get<uint64_t>(), 0u);
  EXPECT_LE(rep.at("bytes_freed").get<uint64_t>(), history);
  EXPECT_EQ(segment_bytes(store), before - rep.at("bytes_freed").get<uint64_t>());
  EXPECT_EQ(test::store_digest(store, Env::posix(), 4), v1);
  EXPECT_EQ(test::store_digest(store, Env::posix(), 5), v3);
  r = test::run_hv("info --version 2 " + store);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("version 2 was dropped by hv compact (versions 4 to 5 are readable)"),
            std::string::npos)
      << r.output;

  // hv log still lists all five, and says which were dropped.
  r = test::run_hv("log --json " + store);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json log = json::parse(r.output);
  ASSERT_EQ(log.size(), 5u);
  EXPECT_FALSE(log[2].at("readable").get<bool>());
  EXPECT_TRUE(log[3].at("readable").get<bool>());
  EXPECT_EQ(log[3].at("note").at("op"), "revert");
  EXPECT_EQ(log[1].at("note").at("op"), "ops.select");
  r = test::run_hv("log " + store);
  EXPECT_NE(r.output.find("[dropped by hv compact]"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("hv revert: reads as version 1"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace hv
