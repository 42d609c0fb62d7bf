// libFuzzer: one tile block through decode_tile_block (magic, checksum, key, column
// directory, zstd, delta and shuffle decoding). The checksum is recomputed over the
// input first when it is at least a header long, so mutations reach the decoder behind
// it; the raw bytes are decoded too. Seeds: tests/fuzz/corpus/tile (blocks of the seed
// store in zstd and zstd-q16; lossy-*.block: the lossy codec with its camera terms; all
// of block version 3; *-v4-20.block: block version 4, sparse residuals, from 20 samples
// of tests/store/tile_codec_test.cpp's camera_surfels and test_rig(false), seed 4004).
#include <zlib.h>

#include <cstring>
#include <string>
#include <vector>

#include "store/tile_codec.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  hv::Grid grid;
  grid.cell_size = 0.5;
  grid.cell_frames = 4;
  grid.fps = 25;
  std::string bytes(reinterpret_cast<const char*>(data), size);
  std::vector<hv::Hypersurfel> out;
  (void)hv::decode_tile_block(bytes, grid, hv::TileKey{0, 0, 0, 0}, "fuzz", &out);
  if (bytes.size() >= 8) {  // the last 4 bytes are the CRC of the rest (tile_codec.cpp)
    const uint32_t crc = static_cast<uint32_t>(crc32(
        0L, reinterpret_cast<const Bytef*>(bytes.data()), static_cast<uInt>(bytes.size() - 4)));
    std::memcpy(&bytes[bytes.size() - 4], &crc, 4);
    out.clear();
    (void)hv::decode_tile_block(bytes, grid, hv::TileKey{0, 0, 0, 0}, "fuzz", &out);
  }
  return 0;
}
