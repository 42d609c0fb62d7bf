#pragma once
// CRC-32, the zlib and gzip polynomial (docs/format/store.md), of every checksummed block
// and file of a store: libdeflate's, which folds with carry-less multiplies where the CPU
// has them (3-4x zlib's table-driven crc32 on this VM, the same values; tile_codec_test
// checks blocks against zlib's).
#include <libdeflate.h>

#include <cstddef>
#include <cstdint>

namespace hv {

inline uint32_t crc32_of(const void* data, size_t n) { return libdeflate_crc32(0, data, n); }

}  // namespace hv
