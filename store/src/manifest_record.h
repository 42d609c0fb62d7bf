#pragma once
// The manifest's records as types (docs/format/store.md, "Manifest"), each with its
// encoder and decoder here beside it, in the manner of LevelDB's VersionEdit::EncodeTo /
// DecodeFrom: a header, a transaction's begin, its checkpoints (the pieces of its
// VersionEdit), its commit or its abort. Replay (Store::load), commits and the manifest
// rewrite all go through encode_record / decode_record; the record framing (length,
// checksum, the torn-tail rule) is manifest_log.h's.

#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "store/base/status.h"
#include "store/model/grid.h"
#include "store/store.h"
#include "store/tile_codec.h"
#include "store/version.h"

namespace hv {

struct HeaderRecord {
  int format = kStoreFormatVersion;
  std::string store_id;  // "" in format 1
  Grid grid;
  double units_per_metre = 1.0;
  TileCodec codec = TileCodec::kZstd;
  int zstd_level = 1;
  uint64_t next_segment = 1;   // above every segment number used (format 8; 1 when absent)
  uint64_t next_txn = 1;       // above every transaction id used (format 8; 1 when absent)
  std::set<uint64_t> orphans;  // a repair's: segments whose records were lost

  bool operator==(const HeaderRecord& o) const;
};

struct BeginRecord {
  uint64_t txn = 0;
  std::string kind;
  std::string meta;  // the writer's JSON text (ingest: the capture's fingerprint)
  bool operator==(const BeginRecord& o) const {
    return txn == o.txn && kind == o.kind && meta == o.meta;
  }
};

// One checkpoint: a piece of its transaction's VersionEdit, made durable.
struct CheckpointRecord {
  uint64_t txn = 0;
  std::string progress;  // the writer's JSON text
  // A short revert (edit.revert_to set, nothing else): the transaction reads as version
  // revert_to did, rebuilt by replay. Otherwise the edit's every field.
  VersionEdit edit;
  bool short_revert = false;
  // The edit's blocks packed (block_list.h, format 6 on). On encode, when not empty, it is
  // written as is (the lists a writer packed once); on decode, "" for blocks written as
  // arrays (formats 1 to 5).
  std::string packed;
  std::optional<std::vector<StoreVersion>> history;  // a snapshot's: the versions before it
  std::set<uint64_t> dead;  // a snapshot's: compacted segments not yet removed
};

struct CommitRecord {
  uint64_t txn = 0;
  std::string note;  // the version's note (hv log), "" for none
  bool operator==(const CommitRecord& o) const { return txn == o.txn && note == o.note; }
};

struct AbortRecord {
  uint64_t txn = 0;
  bool operator==(const AbortRecord& o) const { return txn == o.txn; }
};

using ManifestRecordValue =
    std::variant<HeaderRecord, BeginRecord, CheckpointRecord, CommitRecord, AbortRecord>;

// The record's JSON text (one record's payload).
std::string encode_record(const ManifestRecordValue& record);
// The record a payload holds. Corruption saying what is wrong (not where: the caller names
// the file and offset) for text that is not a record of a known type and shape; `where`
// names the manifest in errors from inside a field (the rig's cameras).
Status decode_record(std::string_view payload, const std::string& where, ManifestRecordValue* out);

}  // namespace hv
