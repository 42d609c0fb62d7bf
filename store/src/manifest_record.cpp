// The manifest's typed records: encode and decode (manifest_record.h).
#include "store/src/manifest_record.h"

#include <nlohmann/json.hpp>

#include "store/model/camera.h"
#include "store/src/block_list.h"

namespace hv {
namespace {

using json = nlohmann::json;

BlockRef block_from_json(const json& j) {
  BlockRef b;
  b.segment = j.at(0).get<uint64_t>();
  b.offset = j.at(1).get<uint64_t>();
  b.size = j.at(2).get<uint32_t>();
  b.count = j.at(3).get<uint32_t>();
  b.key = TileKey{j.at(4).get<int32_t>(), j.at(5).get<int32_t>(), j.at(6).get<int32_t>(),
                  j.at(7).get<int32_t>()};
  for (int i = 0; i < 4; ++i) {
    b.bounds.lo[i] = j.at(8 + i).get<float>();
    b.bounds.hi[i] = j.at(12 + i).get<float>();
  }
  b.selection_bits =
      j.size() > 16 ? j.at(16).get<uint32_t>() : ~uint32_t{0};  // unknown before format 3
  return b;
}

json objects_to_json(const std::vector<Eigen::Matrix4d>& v) {
  json a = json::array();
  for (const Eigen::Matrix4d& m : v)
    a.push_back(std::vector<double>(m.data(), m.data() + 16));  // column-major
  return a;
}

std::vector<Eigen::Matrix4d> objects_from_json(const json& a) {
  std::vector<Eigen::Matrix4d> v;
  for (const json& j : a) {
    const auto d = j.get<std::vector<double>>();
    if (d.size() != 16)
      throw json::other_error::create(501, "an object matrix has 16 numbers", nullptr);
    Eigen::Matrix4d m;
    for (int i = 0; i < 16; ++i) m.data()[i] = d[i];
    v.push_back(m);
  }
  return v;
}

json history_to_json(const std::vector<StoreVersion>& h) {
  json a = json::array();
  for (const StoreVersion& v : h) a.push_back(json::array({v.version, v.kind, v.note}));
  return a;
}

json selections_to_json(const std::map<std::string, SelectionInfo>& m) {
  json j = json::object();
  for (const auto& [name, info] : m) j[name] = json::array({info.bit, info.count});
  return j;
}

std::map<std::string, SelectionInfo> selections_from_json(const json& j) {
  std::map<std::string, SelectionInfo> m;
  for (auto it = j.begin(); it != j.end(); ++it) {
    m[it.key()] = SelectionInfo{it.value().at(0).get<int>(), it.value().at(1).get<uint64_t>()};
  }
  return m;
}

json keys_to_json(const std::set<TileKey>& keys) {
  json j = json::array();
  for (const TileKey& k : keys) j.push_back(json::array({k.x, k.y, k.z, k.t}));
  return j;
}

// One checkpoint record's share of a transaction's edit (docs/format/store.md).
// `short_revert`: a revert is written as the number of the version it reads as (replay
// rebuilds it), which only works while that version is readable.
// `packed`: the blocks already packed (pack_block_list(e.blocks)), or nullptr.
void edit_to_record(const VersionEdit& e, json* cp, bool short_revert,
                    const std::string* packed = nullptr) {
  if (e.revert_to && short_revert) {
    (*cp)["revert_to"] = e.revert_to;
    (*cp)["frames"] = json::array();
    (*cp)["blocks"] = json::array();
    return;
  }
  (*cp)["blocks"] =
      packed
          ? *packed
          : pack_block_list(e.blocks);  // format 6; earlier formats wrote arrays (block_from_json)
  (*cp)["frames"] = e.frames;
  if (e.reset) (*cp)["reset"] = true;
  if (!e.replaced.empty()) (*cp)["replaced"] = keys_to_json(e.replaced);
  if (e.selections) (*cp)["selections"] = selections_to_json(*e.selections);
  if (e.next_id) (*cp)["next_id"] = e.next_id;
  if (e.rig) (*cp)["rig"] = cameras_to_json(*e.rig);
  if (e.objects) (*cp)["objects"] = objects_to_json(*e.objects);
}

// The inverse (a short revert is left to the caller: e->revert_to set, nothing else);
// json::exception from a malformed field is decode_record's to turn into Corruption. *packed: the
// record's packed block list, or "" for blocks written as arrays.
Status edit_from_record(const json& rec, const std::string& where, VersionEdit* e,
                        std::string* packed) {
  e->revert_to = rec.value("revert_to", uint64_t{0});
  e->reset = rec.value("reset", false);
  const json& blocks = rec.at("blocks");
  packed->clear();
  if (blocks.is_string()) {
    *packed = blocks.get_ref<const std::string&>();
    const Status st = unpack_block_list(*packed, &e->blocks);
    if (!st.is_ok())
      return Status::corruption("malformed record: " +
                                st.message());  // named with the record's offset
  } else {
    for (const json& b : blocks) e->blocks.push_back(block_from_json(b));
  }
  for (const json& f : rec.at("frames")) e->frames.insert(f.get<int32_t>());
  if (rec.contains("replaced")) {
    for (const json& k : rec.at("replaced")) {
      e->replaced.insert(TileKey{k.at(0).get<int32_t>(), k.at(1).get<int32_t>(),
                                 k.at(2).get<int32_t>(), k.at(3).get<int32_t>()});
    }
  }
  if (rec.contains("selections")) e->selections = selections_from_json(rec.at("selections"));
  if (rec.contains("next_id")) e->next_id = rec.at("next_id").get<uint64_t>();
  if (rec.contains("objects")) e->objects = objects_from_json(rec.at("objects"));
  if (rec.contains("rig")) {
    std::vector<Camera> rig;
    HV_RETURN_IF_ERROR(cameras_from_json(rec.at("rig").get<std::string>(), where, &rig));
    e->rig = std::move(rig);
  }
  return Status::ok();
}

std::vector<StoreVersion> history_from_json(const json& a) {
  std::vector<StoreVersion> h;
  for (const json& v : a)
    h.push_back(StoreVersion{v.at(0).get<uint64_t>(), v.at(1).get<std::string>(),
                             v.at(2).get<std::string>()});
  return h;
}

json encode(const HeaderRecord& h) {
  json j = {
      {"type", "header"},
      {"format", h.format},
      {"store_id", h.store_id},
      {"grid",
       {{"cell_size", h.grid.cell_size}, {"cell_frames", h.grid.cell_frames}, {"fps", h.grid.fps}}},
      {"units_per_metre", h.units_per_metre},
      {"codec", codec_name(h.codec)},
      {"zstd_level", h.zstd_level},
      {"next_segment", h.next_segment},
      {"next_txn", h.next_txn}};
  if (!h.orphans.empty()) j["orphans"] = h.orphans;
  return j;
}
json encode(const BeginRecord& b) {
  return {{"type", "txn_begin"}, {"txn", b.txn}, {"kind", b.kind}, {"meta", b.meta}};
}
json encode(const CheckpointRecord& c) {
  json j = {{"type", "checkpoint"}, {"txn", c.txn}, {"progress", c.progress}};
  edit_to_record(c.edit, &j, c.short_revert, c.packed.empty() ? nullptr : &c.packed);
  if (c.history) j["history"] = history_to_json(*c.history);
  if (!c.dead.empty()) j["dead"] = c.dead;
  return j;
}
json encode(const CommitRecord& c) {
  json j = {{"type", "txn_commit"}, {"txn", c.txn}};
  if (!c.note.empty()) j["note"] = c.note;
  return j;
}
json encode(const AbortRecord& a) { return {{"type", "txn_abort"}, {"txn", a.txn}}; }

Status decode_json(const json& rec, const std::string& where, ManifestRecordValue* out) {
  const std::string type = rec.at("type").get<std::string>();
  if (type == "header") {
    HeaderRecord h;
    h.format = rec.at("format").get<int>();
    if (h.format < kOldestStoreFormatVersion || h.format > kStoreFormatVersion) {
      *out = std::move(h);  // the rest is another hv's to read: replay reports the format
      return Status::ok();
    }
    const json& g = rec.at("grid");
    h.grid.cell_size = g.at("cell_size").get<double>();
    h.grid.cell_frames = g.at("cell_frames").get<int32_t>();
    h.grid.fps = g.at("fps").get<double>();
    h.units_per_metre = rec.at("units_per_metre").get<double>();
    if (!parse_codec(rec.at("codec").get<std::string>(), &h.codec))
      return Status::corruption("unknown codec");
    h.zstd_level = rec.at("zstd_level").get<int>();
    h.next_segment = rec.value("next_segment", uint64_t{1});
    h.next_txn = rec.value("next_txn", uint64_t{1});
    if (rec.contains("orphans")) {
      for (const json& o : rec.at("orphans")) h.orphans.insert(o.get<uint64_t>());
    }
    h.store_id = rec.value("store_id", std::string());
    *out = std::move(h);
  } else if (type == "txn_begin") {
    *out = BeginRecord{rec.at("txn").get<uint64_t>(), rec.at("kind").get<std::string>(),
                       rec.at("meta").get<std::string>()};
  } else if (type == "checkpoint") {
    CheckpointRecord c;
    c.txn = rec.at("txn").get<uint64_t>();
    c.progress = rec.at("progress").get<std::string>();
    HV_RETURN_IF_ERROR(edit_from_record(rec, where, &c.edit, &c.packed));
    c.short_revert = c.edit.revert_to && !c.edit.reset;
    if (rec.contains("history")) c.history = history_from_json(rec.at("history"));
    if (rec.contains("dead")) {
      for (const json& d : rec.at("dead")) c.dead.insert(d.get<uint64_t>());
    }
    *out = std::move(c);
  } else if (type == "txn_commit") {
    *out = CommitRecord{rec.at("txn").get<uint64_t>(), rec.value("note", std::string())};
  } else if (type == "txn_abort") {
    *out = AbortRecord{rec.at("txn").get<uint64_t>()};
  } else {
    return Status::corruption("unknown record type '" + type + "'");
  }
  return Status::ok();
}

}  // namespace

bool HeaderRecord::operator==(const HeaderRecord& o) const {
  return format == o.format && store_id == o.store_id && grid.cell_size == o.grid.cell_size &&
         grid.cell_frames == o.grid.cell_frames && grid.fps == o.grid.fps &&
         units_per_metre == o.units_per_metre && codec == o.codec && zstd_level == o.zstd_level &&
         next_segment == o.next_segment && next_txn == o.next_txn && orphans == o.orphans;
}

std::string encode_record(const ManifestRecordValue& record) {
  return std::visit([](const auto& r) { return encode(r).dump(); }, record);
}

Status decode_record(std::string_view payload, const std::string& where, ManifestRecordValue* out) {
  const json rec = json::parse(payload.begin(), payload.end(), nullptr, false);
  if (rec.is_discarded() || !rec.is_object())
    return Status::corruption("the record is not a JSON object");
  try {
    return decode_json(rec, where, out);
  } catch (const json::exception& e) {
    return Status::corruption(std::string("malformed record: ") + e.what());
  }
}

}  // namespace hv
