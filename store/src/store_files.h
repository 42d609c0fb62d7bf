#pragma once
// The names and small fixed formats of the files in a store folder (docs/format/store.md):
// CURRENT, LOCK, MANIFEST-NNNNNN, NNNNNN.hvseg and its header. Internal to store/.
#include <cstdint>
#include <string>
#include <string_view>

#include "store/base/status.h"
#include "store/env.h"

namespace hv {

inline constexpr char kCurrentFile[] = "CURRENT";
inline constexpr char kLockFile[] = "LOCK";
inline constexpr char kCurrentTmpFile[] = "CURRENT.tmp";  // write_file_atomic's temp name
inline constexpr char kSegmentMagicV1[] = "HVSEG001";     // 8 bytes, then blocks
inline constexpr char kSegmentMagicV2[] = "HVSEG002";     // 8 bytes, store id (16), blocks
inline constexpr char kSegmentMagicV3[] = "HVSEG003";  // 8 bytes, store id (16), txn (u64), blocks
inline constexpr size_t kSegmentMagicSize = 8;
inline constexpr size_t kStoreIdSize = 16;  // lowercase hex of 64 random bits

// "MANIFEST-000012" -> 12 with prefix "MANIFEST-" and suffix ""; false if not that shape
// (digits only, at most 18 of them so the number fits).
bool parse_numbered(const std::string& name, const std::string& prefix, const std::string& suffix,
                    uint64_t* id);
std::string segment_name(uint64_t id);   // "000012.hvseg"
std::string manifest_name(uint64_t id);  // "MANIFEST-000012"

// CURRENT: "MANIFEST-000012\ncrc32=1a2b3c4d\n" (the CRC-32 of the first line); a line
// without the checksum (as early stores wrote) is read too.
std::string encode_current(uint64_t manifest_id);
Status decode_current(const std::string& path, const std::string& text, uint64_t* manifest_id);

// A new store id: 64 random bits as 16 hex digits.
std::string new_store_id();
// The bytes a segment starts with: the v3 magic, the store id and the id of the
// transaction that writes it (32 bytes). The transaction tells a segment whose records
// the manifest lost (a transaction it never saw begin) from a killed writer's.
std::string segment_header(const std::string& store_id, uint64_t txn);
inline constexpr size_t kSegmentHeaderMaxSize = 32;
// A segment is sealed when the writer finishes it, just before the checkpoint record
// that names its blocks: 8 bytes "HVSEAL02" then the length of what precedes (u64).
// An unsealed segment is what a killed writer leaves; only those are ever collected.
inline constexpr size_t kSegmentSealSize = 16;
std::string segment_seal(uint64_t size_before);
bool is_sealed(std::string_view tail, uint64_t file_size);
// The store id a segment header names; "" for a v1 segment (magic only). `txn` (if not
// null): the writing transaction's id for a v3 segment, -1 before. Corruption if `head`
// (the file's first bytes) starts with no known magic.
Status parse_segment_header(const std::string& path, std::string_view head, std::string* store_id,
                            int64_t* txn = nullptr);

// What a segment file's two ends say: its size, the store id its header names ("" for
// format 1) and whether it is sealed. NotFound if missing, Corruption for a bad magic.
struct SegmentEnds {
  uint64_t size = 0;
  std::string store_id;
  int64_t txn = -1;  // the transaction that wrote it (v3 segments); -1: not recorded
  bool sealed = false;
};
Status read_segment_ends(Env* env, const std::string& file, SegmentEnds* out);

}  // namespace hv
