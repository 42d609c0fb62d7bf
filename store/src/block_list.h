#pragma once
// A checkpoint record's block references, packed (store format 6; docs/format/store.md,
// "Block lists"): column by column, integers as zigzag deltas of the previous block's,
// byte-shuffled, one zstd frame, base64 in the record's JSON. A block a frame of every
// tile makes the block list most of a manifest; as JSON arrays it was 173-188 bytes a
// block (docs/PERFORMANCE.md, "Opening a long store") and its parse most of the open.

#include <string>
#include <vector>

#include "store/base/status.h"
#include "store/version.h"

namespace hv {

std::string pack_block_list(const std::vector<BlockRef>& blocks);
// The number of references in a packed list, from its header alone (false: no list).
bool block_list_count(const std::string& text, uint64_t* n);
// Appends to *out. Corruption for anything that is not such a list.
Status unpack_block_list(const std::string& text, std::vector<BlockRef>* out);

}  // namespace hv
