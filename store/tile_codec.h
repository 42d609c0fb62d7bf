#pragma once
// Encoding of one tile fragment ("block") as a compressed, checksummed columnar record.
// The byte layout is specified in docs/format/store.md ("Tile block"); pure functions,
// safe to call from any number of threads at once.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "store/base/status.h"
#include "store/model/camera.h"
#include "store/model/grid.h"
#include "store/model/hypersurfel.h"

namespace hv {

enum class TileCodec : uint8_t {
  kZstd = 0,     // every attribute lossless: byte-shuffled columns, zstd
  kZstdQ16 = 1,  // as kZstd, but positions quantised to 16 bits per axis inside the tile
  // Lossy: a sample's position as depth and pixel on its camera's ray, its tangents as
  // tilt angles wherever the camera predicts them (docs/format/store.md, "Lossy codec").
  kZstdLossy = 2,
};

const char* codec_name(TileCodec c);
bool parse_codec(const std::string& name, TileCodec* out);

struct EncodedBlock {
  TileKey key;
  uint32_t count = 0;
  Bounds4 bounds;
  uint32_t selection_bits = 0;  // OR of the samples' selection bits (the manifest keeps it)
  std::string bytes;
};

// Encodes surfels[0..n) (all inside tile `key` of `grid`) at zstd level `level`.
// `rig` is the capture rig by Hypersurfel::camera index: each sample's tangents are
// predicted from its camera (Eq. 1-2) and only the depth slopes and the residual bits are
// stored, exactly (docs/format/store.md, "Tangent prediction"). The block carries the
// camera terms it used, so decoding needs no rig; samples of cameras outside `rig` (or
// with an empty rig) are stored just as exactly, only larger.
EncodedBlock encode_tile_block(const Grid& grid, TileCodec codec, int level, const TileKey& key,
                               const Hypersurfel* surfels, size_t n,
                               const std::vector<Camera>& rig = {});

// Decodes a block, checking magic, checksum, key and sizes, and appends to *out.
// `where` names the block's origin (file and offset) in error messages.
Status decode_tile_block(std::string_view bytes, const Grid& grid, const TileKey& expected_key,
                         const std::string& where, std::vector<Hypersurfel>* out);

// Largest position error (scene units, per axis) the codec introduces on this grid; for
// kZstdLossy, along the capturing camera's axis (across it, 1/512 of a pixel's footprint).
double codec_position_error(const Grid& grid, TileCodec codec);

}  // namespace hv
