// The manifest's typed records (store/src/manifest_record.h): every record round-trips
// through its encoder and decoder field by field (after LevelDB's version_edit_test), the
// older layouts still decode, and text that is not a record is Corruption saying why.
#include "store/src/manifest_record.h"

#include <gtest/gtest.h>

#include <cstring>

#include "store/model/camera.h"
#include "store/src/block_list.h"

namespace hv {
namespace {

ManifestRecordValue round_trip(const ManifestRecordValue& in) {
  const std::string text = encode_record(in);
  ManifestRecordValue out;
  const Status s = decode_record(text, "MANIFEST-000001", &out);
  EXPECT_TRUE(s.is_ok()) << s.to_string() << "\n" << text;
  EXPECT_EQ(encode_record(out), text);  // and its text again, byte for byte
  return out;
}

BlockRef block(int i) {
  BlockRef b;
  b.key = TileKey{i, -i, 3, 7 * i};
  b.segment = 2 + i / 3;
  b.offset = 16 + 1000 * (i % 3);
  b.size = 1000;
  b.count = 40 + i;
  for (int k = 0; k < 4; ++k) {
    b.bounds.lo[k] = -1.5f * i - k;
    b.bounds.hi[k] = 0.25f * i + k;
  }
  b.selection_bits = 5u << i;
  return b;
}

CheckpointRecord full_checkpoint() {
  CheckpointRecord c;
  c.txn = 42;
  c.progress = R"({"frames_done": 3, "name": "a \"quoted\" name"})";
  VersionEdit& e = c.edit;
  for (int i = 0; i < 7; ++i) e.blocks.push_back(block(i));
  e.replaced = {TileKey{0, 0, 0, 0}, TileKey{-3, 2, 1, 9}};
  e.frames = {0, 1, 2, 1001};
  e.selections =
      std::map<std::string, SelectionInfo>{{"figure", {0, 1234}}, {"ball \"b\" \\ é", {5, 7}}};
  Camera cam;
  cam.name = "cam0";
  cam.width = 64;
  cam.height = 48;
  cam.K << 50, 0, 31.5, 0, 51, 23.5, 0, 0, 1;
  cam.k1 = -0.1;
  cam.t = Eigen::Vector3d(0.5, -1, 2);
  e.rig = std::vector<Camera>{cam};
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m(0, 3) = 0.125;
  m(1, 2) = -2;
  e.objects = std::vector<Eigen::Matrix4d>{Eigen::Matrix4d::Identity(), m, Eigen::Matrix4d::Zero()};
  e.next_id = 99;
  e.reset = true;
  c.history = std::vector<StoreVersion>{{1, "ingest", ""}, {2, "select", R"({"op":"ops.select"})"}};
  c.dead = {3, 8};
  return c;
}

void expect_same_edit(const VersionEdit& a, const VersionEdit& b) {
  ASSERT_EQ(a.blocks.size(), b.blocks.size());
  for (size_t i = 0; i < a.blocks.size(); ++i) {
    EXPECT_EQ(a.blocks[i].key, b.blocks[i].key);
    EXPECT_EQ(a.blocks[i].segment, b.blocks[i].segment);
    EXPECT_EQ(a.blocks[i].offset, b.blocks[i].offset);
    EXPECT_EQ(a.blocks[i].size, b.blocks[i].size);
    EXPECT_EQ(a.blocks[i].count, b.blocks[i].count);
    EXPECT_EQ(std::memcmp(&a.blocks[i].bounds, &b.blocks[i].bounds, sizeof(Bounds4)), 0);
    EXPECT_EQ(a.blocks[i].selection_bits, b.blocks[i].selection_bits);
  }
  EXPECT_EQ(a.replaced, b.replaced);
  EXPECT_EQ(a.frames, b.frames);
  EXPECT_EQ(a.reset, b.reset);
  EXPECT_EQ(a.next_id, b.next_id);
  EXPECT_EQ(a.revert_to, b.revert_to);
  ASSERT_EQ(a.selections.has_value(), b.selections.has_value());
  if (a.selections) {
    ASSERT_EQ(a.selections->size(), b.selections->size());
    for (const auto& [name, info] : *a.selections) {
      ASSERT_TRUE(b.selections->count(name)) << name;
      EXPECT_EQ(b.selections->at(name).bit, info.bit);
      EXPECT_EQ(b.selections->at(name).count, info.count);
    }
  }
  ASSERT_EQ(a.rig.has_value(), b.rig.has_value());
  if (a.rig) {
    EXPECT_EQ(cameras_to_json(*a.rig), cameras_to_json(*b.rig));
  }
  ASSERT_EQ(a.objects.has_value(), b.objects.has_value());
  if (a.objects) {
    ASSERT_EQ(a.objects->size(), b.objects->size());
    for (size_t i = 0; i < a.objects->size(); ++i) EXPECT_EQ((*a.objects)[i], (*b.objects)[i]);
  }
}

TEST(ManifestRecord, HeaderBeginCommitAndAbortRoundTrip) {
  HeaderRecord h;
  h.store_id = "7a45242870581652";
  h.grid.cell_size = 0.5;
  h.grid.cell_frames = 8;
  h.grid.fps = 30000.0 / 1001.0;
  h.units_per_metre = 1000;
  h.codec = TileCodec::kZstd;
  h.zstd_level = 3;
  h.next_segment = 17;
  h.next_txn = 9;
  h.orphans = {4, 5};
  EXPECT_EQ(std::get<HeaderRecord>(round_trip(h)), h);
  h.orphans.clear();  // written only when there are some
  EXPECT_EQ(std::get<HeaderRecord>(round_trip(h)), h);
  EXPECT_EQ(encode_record(h).find("orphans"), std::string::npos);

  const BeginRecord b{12, "edit", R"({"what":"delete \"ball\""})"};
  EXPECT_EQ(std::get<BeginRecord>(round_trip(b)), b);
  for (const CommitRecord& c :
       {CommitRecord{12, ""}, CommitRecord{12, R"({"op":"revert","to":2})"}}) {
    EXPECT_EQ(std::get<CommitRecord>(round_trip(c)), c);
  }
  EXPECT_EQ(std::get<AbortRecord>(round_trip(AbortRecord{77})), AbortRecord{77});
}

TEST(ManifestRecord, ACheckpointKeepsEveryFieldOfItsEdit) {
  const CheckpointRecord in = full_checkpoint();
  const auto out = std::get<CheckpointRecord>(round_trip(in));
  EXPECT_EQ(out.txn, in.txn);
  EXPECT_EQ(out.progress, in.progress);
  expect_same_edit(in.edit, out.edit);
  ASSERT_TRUE(out.history.has_value());
  ASSERT_EQ(out.history->size(), 2u);
  EXPECT_EQ((*out.history)[1].note, (*in.history)[1].note);
  EXPECT_EQ(out.dead, in.dead);
  EXPECT_FALSE(out.short_revert);
  EXPECT_EQ(out.packed, pack_block_list(in.edit.blocks));  // format 6 on: packed

  // A checkpoint with nothing but a further block list (how a rewrite writes them).
  CheckpointRecord more;
  more.txn = 3;
  more.packed = pack_block_list({block(1), block(2)});
  const auto m = std::get<CheckpointRecord>(round_trip(more));
  ASSERT_EQ(m.edit.blocks.size(), 2u);
  EXPECT_TRUE(m.edit.frames.empty());
  EXPECT_FALSE(m.edit.selections.has_value());
  EXPECT_FALSE(m.history.has_value());
}

TEST(ManifestRecord, AShortRevertIsItsVersionNumberAlone) {
  CheckpointRecord r = full_checkpoint();
  r.history.reset();
  r.dead.clear();
  r.edit.revert_to = 2;
  r.short_revert = true;
  const std::string text = encode_record(r);
  EXPECT_EQ(text.find("selections"), std::string::npos) << text;
  const auto out = std::get<CheckpointRecord>(round_trip(r));
  EXPECT_TRUE(out.short_revert);
  EXPECT_EQ(out.edit.revert_to, 2u);
  EXPECT_TRUE(out.edit.blocks.empty());
  // A long revert (its version no longer readable) is the whole snapshot, marked reset;
  // the number it reverted to is not kept (the commit's note says it).
  r.short_revert = false;
  const auto full = std::get<CheckpointRecord>(round_trip(r));
  EXPECT_FALSE(full.short_revert);
  EXPECT_EQ(full.edit.revert_to, 0u);
  r.edit.revert_to = 0;
  expect_same_edit(r.edit, full.edit);
}

// Stores of formats 1 to 5 wrote blocks as arrays of numbers and no next_txn: they decode.
TEST(ManifestRecord, OlderLayoutsDecode) {
  ManifestRecordValue v;
  ASSERT_TRUE(
      decode_record(
          R"({"type":"header","format":1,"grid":{"cell_size":0.5,"cell_frames":8,"fps":25},)"
          R"("units_per_metre":1,"codec":"zstd","zstd_level":1})",
          "M", &v)
          .is_ok());
  const auto& h = std::get<HeaderRecord>(v);
  EXPECT_EQ(h.format, 1);
  EXPECT_EQ(h.store_id, "");
  EXPECT_EQ(h.next_txn, 1u);
  EXPECT_EQ(h.next_segment, 1u);
  ASSERT_TRUE(decode_record(R"({"type":"checkpoint","txn":1,"progress":"",)"
                            R"("blocks":[[1,16,100,5,0,0,0,0,0,0,0,0,1,1,1,0.04]],"frames":[0]})",
                            "M", &v)
                  .is_ok());
  const auto& c = std::get<CheckpointRecord>(v);
  ASSERT_EQ(c.edit.blocks.size(), 1u);
  EXPECT_EQ(c.edit.blocks[0].offset, 16u);
  EXPECT_EQ(c.edit.blocks[0].selection_bits, ~uint32_t{0});  // unknown before format 3
  EXPECT_TRUE(c.packed.empty());
  // A newer hv's header decodes as far as its format, which replay reports.
  ASSERT_TRUE(decode_record(R"({"type":"header","format":99,"something":"new"})", "M", &v).is_ok());
  EXPECT_EQ(std::get<HeaderRecord>(v).format, 99);
}

TEST(ManifestRecord, TextThatIsNotARecordIsCorruptionSayingWhy) {
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"not json", "not a JSON object"},
      {"[1, 2]", "not a JSON object"},
      {R"({"txn": 1})", "malformed record"},
      {R"({"type": "txn_merge", "txn": 1})", "unknown record type 'txn_merge'"},
      {R"({"type": "txn_begin", "txn": 1, "kind": 5, "meta": ""})", "malformed record"},
      {R"({"type": "txn_commit", "txn": "one"})", "malformed record"},
      {R"({"type": "checkpoint", "txn": 1, "progress": "", "frames": [], "blocks": "@@@"})",
       "malformed record"},
      {R"({"type": "header", "format": 8, "grid": {"cell_size": 0.5, "cell_frames": 8, "fps": 25},)"
       R"( "units_per_metre": 1, "codec": "lz77", "zstd_level": 1})",
       "unknown codec"},
  };
  for (const auto& [text, why] : bad) {
    ManifestRecordValue v;
    const Status s = decode_record(text, "M", &v);
    ASSERT_TRUE(s.is_corruption()) << text << ": " << s.to_string();
    EXPECT_NE(s.message().find(why), std::string::npos) << text << ": " << s.message();
  }
}

}  // namespace
}  // namespace hv
