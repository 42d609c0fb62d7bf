#pragma once
// The manifest's record framing (docs/format/store.md, "Manifest"): splitting a
// manifest's bytes into checksummed records, and telling a torn tail (an append a crash
// interrupted) from damage. Internal to store/.
//
// The rule (after LevelDB's log reader and SQLite's journal): only an incomplete last
// record is a torn tail, and only when its bytes are what an interrupted append leaves:
// a record header cut short, a payload that is a strict prefix of one JSON object, or
// zeros where the file grew before its data reached the disk. Anything else (a length
// that runs past the end while other bytes follow, a checksum that fails on a complete
// record, a payload that is not one JSON object) is Corruption, with the file and offset.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "store/base/status.h"

namespace hv {

struct ManifestRecord {
  uint64_t offset = 0;        // of the record's header in the file
  std::string_view payload;   // JSON text (points into the scanned bytes)
  bool after_damage = false;  // salvage_manifest: damaged bytes were skipped just before it
};

struct ManifestScan {
  std::vector<ManifestRecord> records;  // every complete, intact record, in order
  uint64_t torn_offset = 0;             // where an ignored torn tail starts
  uint64_t torn_bytes = 0;              // its size; 0: the file ends on a record boundary
  std::vector<std::pair<uint64_t, uint64_t>> damage;  // salvage_manifest: skipped [begin, end)
};

// Splits `data` (the bytes of the manifest at `path`) into records.
Status scan_manifest(const std::string& path, std::string_view data, ManifestScan* out);

// For hv check --repair: every intact record of a damaged manifest. After damage the
// scan resynchronises at the next offset where a complete record with a valid checksum
// and a JSON-object payload starts; `damage` lists the skipped byte ranges, and each
// record says whether damage came just before it.
void salvage_manifest(std::string_view data, ManifestScan* out);

// length (u32) | CRC-32 of payload (u32) | payload.
std::string frame_manifest_record(std::string_view payload);

// True if `text` is a strict prefix of a JSON text: parsing fails only because the
// input ended (what a torn append of a JSON payload leaves). Exposed for tests.
bool is_json_prefix(std::string_view text);

}  // namespace hv
