// Tile block encoding: docs/format/store.md, section "Tile block".
#include "store/tile_codec.h"

#include <zlib.h>
#include <zstd.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>

#include "store/src/coding.h"

namespace hv {
namespace {

// One zstd context per thread, reused: ZSTD_compress/ZSTD_decompress make and free one
// per call, which cost more than compressing a small column (same output either way).
struct ZstdContexts {
  ZSTD_CCtx* c = ZSTD_createCCtx();
  ZSTD_DCtx* d = ZSTD_createDCtx();
  ~ZstdContexts() {
    ZSTD_freeCCtx(c);
    ZSTD_freeDCtx(d);
  }
};
ZstdContexts& zstd_contexts() {
  thread_local ZstdContexts contexts;
  return contexts;
}
ZSTD_CCtx* compress_context() { return zstd_contexts().c; }
ZSTD_DCtx* decompress_context() { return zstd_contexts().d; }

constexpr uint32_t kBlockMagic = 0x31545648;  // "HVT1"
// 1: normals derived, not stored (column 4 unused). 2: object and id columns.
constexpr uint16_t kBlockVersion = 2;

// One attribute column: where it lives in Hypersurfel, its size and lane width.
struct Column {
  uint8_t id;
  size_t offset;
  size_t size;   // bytes per surfel in memory
  size_t width;  // bytes per scalar lane (shuffle granularity)
  bool delta = false;  // u64 lanes stored as zigzag deltas of the previous sample's
};

const Column kColumns[] = {
    {0, offsetof(Hypersurfel, position), 12, 4}, {1, offsetof(Hypersurfel, t), 4, 4},
    {2, offsetof(Hypersurfel, t1), 12, 4},       {3, offsetof(Hypersurfel, t2), 12, 4},
    {5, offsetof(Hypersurfel, colour), 3, 1},
    {6, offsetof(Hypersurfel, flags), 1, 1},     {7, offsetof(Hypersurfel, camera), 2, 2},
    {8, offsetof(Hypersurfel, label), 4, 4},     {9, offsetof(Hypersurfel, selection), 4, 4},
    {10, offsetof(Hypersurfel, object), 4, 4},   {11, offsetof(Hypersurfel, id), 8, 8, true},
};
constexpr size_t kNumColumns = sizeof(kColumns) / sizeof(kColumns[0]);
constexpr size_t kNumColumnsV1 = 9;  // block version 1: no object, no id

// Ids run in scan order within a block (provenance ids grow by a pixel or a few), so
// their zigzag deltas are small numbers that shuffle into runs of zero bytes.
void delta_encode(std::string* raw, size_t n) {
  uint64_t prev = 0;
  for (size_t i = 0; i < n; ++i) {
    uint64_t v;
    std::memcpy(&v, raw->data() + 8 * i, 8);
    const uint64_t d = v - prev;
    const uint64_t z = (d << 1) ^ static_cast<uint64_t>(static_cast<int64_t>(d) >> 63);
    std::memcpy(raw->data() + 8 * i, &z, 8);
    prev = v;
  }
}

void delta_decode(Hypersurfel* s, size_t n) {
  uint64_t prev = 0;
  for (size_t i = 0; i < n; ++i) {
    const uint64_t z = s[i].id;
    prev += (z >> 1) ^ (~(z & 1) + 1);
    s[i].id = prev;
  }
}

// Gathers one column of n surfels into raw bytes, lanes shuffled so that byte k of
// every scalar lies together (exponents with exponents): zstd then finds the runs.
std::string gather_shuffled(const Hypersurfel* s, size_t n, const Column& c) {
  const size_t lanes = c.size / c.width;
  const size_t stride = n * lanes;  // scalars in the column
  std::string out(stride * c.width, '\0');
  // Lane-major (all x, then all y, ...), byte plane by byte plane. The inner loop walks
  // the surfels in order and writes sequentially, which keeps both sides in cache.
  for (size_t l = 0; l < lanes; ++l) {
    for (size_t b = 0; b < c.width; ++b) {
      char* dst = &out[b * stride + l * n];
      const auto* src = reinterpret_cast<const char*>(s) + c.offset + l * c.width + b;
      for (size_t i = 0; i < n; ++i) dst[i] = src[i * sizeof(Hypersurfel)];
    }
  }
  return out;
}

// Byte-shuffles n scalars of `width` bytes held contiguously.
std::string shuffle_plain(const std::string& plain, size_t n, size_t width) {
  std::string out(plain.size(), '\0');
  for (size_t b = 0; b < width; ++b) {
    for (size_t i = 0; i < n; ++i) out[b * n + i] = plain[i * width + b];
  }
  return out;
}

void scatter_shuffled(const std::string& in, size_t n, const Column& c, Hypersurfel* s) {
  const size_t lanes = c.size / c.width;
  const size_t stride = n * lanes;
  for (size_t l = 0; l < lanes; ++l) {
    for (size_t b = 0; b < c.width; ++b) {
      const char* src = &in[b * stride + l * n];
      auto* dst = reinterpret_cast<char*>(s) + c.offset + l * c.width + b;
      for (size_t i = 0; i < n; ++i) dst[i * sizeof(Hypersurfel)] = src[i];
    }
  }
}

// Positions as tile-local 16-bit fixed point: q = round((p - origin) / cell * 65535).
std::string gather_q16(const Hypersurfel* s, size_t n, const Grid& g, const TileKey& k) {
  double origin[3];
  g.tile_origin(k, origin);
  std::string raw(n * 6, '\0');
  for (int a = 0; a < 3; ++a) {
    for (size_t i = 0; i < n; ++i) {
      double f = (s[i].position[a] - origin[a]) / g.cell_size;
      long q = std::lround(std::clamp(f, 0.0, 1.0) * 65535.0);
      uint16_t v = static_cast<uint16_t>(q);
      const size_t scalar = a * n + i;
      raw[scalar] = static_cast<char>(v & 0xff);
      raw[3 * n + scalar] = static_cast<char>(v >> 8);  // high bytes after all lows
    }
  }
  return raw;
}

void scatter_q16(const std::string& raw, size_t n, const Grid& g, const TileKey& k,
                 Hypersurfel* s) {
  double origin[3];
  g.tile_origin(k, origin);
  for (int a = 0; a < 3; ++a) {
    for (size_t i = 0; i < n; ++i) {
      const size_t scalar = a * n + i;
      uint16_t v = static_cast<uint16_t>(static_cast<uint8_t>(raw[scalar]) |
                                         (static_cast<uint8_t>(raw[3 * n + scalar]) << 8));
      s[i].position[a] = static_cast<float>(origin[a] + v / 65535.0 * g.cell_size);
    }
  }
}

}  // namespace

const char* codec_name(TileCodec c) {
  switch (c) {
    case TileCodec::kZstd: return "zstd";
    case TileCodec::kZstdQ16: return "zstd-q16";
  }
  return "unknown";
}

bool parse_codec(const std::string& name, TileCodec* out) {
  if (name == "zstd") {
    *out = TileCodec::kZstd;
  } else if (name == "zstd-q16") {
    *out = TileCodec::kZstdQ16;
  } else {
    return false;
  }
  return true;
}

double codec_position_error(const Grid& grid, TileCodec codec) {
  if (codec == TileCodec::kZstdQ16) return 0.5 * grid.cell_size / 65535.0;
  return 0.0;
}

EncodedBlock encode_tile_block(const Grid& grid, TileCodec codec, int level, const TileKey& key,
                               const Hypersurfel* surfels, size_t n) {
  EncodedBlock b;
  b.key = key;
  b.count = static_cast<uint32_t>(n);
  for (size_t i = 0; i < n; ++i) {
    const float p[4] = {surfels[i].position[0], surfels[i].position[1], surfels[i].position[2],
                        surfels[i].t};
    b.bounds.extend(p);
    b.selection_bits |= surfels[i].selection;
  }
  std::string& out = b.bytes;
  put_fixed32(&out, kBlockMagic);
  put_fixed16(&out, kBlockVersion);
  out.push_back(static_cast<char>(codec));
  out.push_back(static_cast<char>(kNumColumns));
  put_fixed32(&out, static_cast<uint32_t>(key.x));
  put_fixed32(&out, static_cast<uint32_t>(key.y));
  put_fixed32(&out, static_cast<uint32_t>(key.z));
  put_fixed32(&out, static_cast<uint32_t>(key.t));
  put_fixed32(&out, b.count);

  std::string payloads;
  const size_t dir_pos = out.size();
  out.resize(out.size() + kNumColumns * 12);
  for (size_t ci = 0; ci < kNumColumns; ++ci) {
    const Column& c = kColumns[ci];
    std::string raw;
    if (c.id == 0 && codec == TileCodec::kZstdQ16) {
      raw = gather_q16(surfels, n, grid, key);
    } else if (c.delta) {
      std::string plain(n * 8, '\0');
      for (size_t i = 0; i < n; ++i) std::memcpy(&plain[8 * i], reinterpret_cast<const char*>(&surfels[i]) + c.offset, 8);
      delta_encode(&plain, n);
      raw = shuffle_plain(plain, n, c.width);
    } else {
      raw = gather_shuffled(surfels, n, c);
    }
    std::string comp(ZSTD_compressBound(raw.size()), '\0');
    size_t z = ZSTD_compressCCtx(compress_context(), comp.data(), comp.size(), raw.data(), raw.size(), level);
    comp.resize(ZSTD_isError(z) ? 0 : z);
    char* d = &out[dir_pos + ci * 12];
    d[0] = static_cast<char>(c.id);
    d[1] = d[2] = d[3] = 0;
    encode_fixed32(d + 4, static_cast<uint32_t>(raw.size()));
    encode_fixed32(d + 8, static_cast<uint32_t>(comp.size()));
    payloads += comp;
  }
  out += payloads;
  put_fixed32(&out, static_cast<uint32_t>(crc32(0L, reinterpret_cast<const Bytef*>(out.data()),
                                                static_cast<uInt>(out.size()))));
  return b;
}

Status decode_tile_block(std::string_view bytes, const Grid& grid, const TileKey& expected_key,
                         const std::string& where, std::vector<Hypersurfel>* out) {
  auto bad = [&](const std::string& why) { return Status::corruption(where + ": " + why); };
  constexpr size_t kHeader = 4 + 2 + 1 + 1 + 16 + 4;
  if (bytes.size() < kHeader + 4) return bad("tile block too short");
  const uint32_t stored_crc = decode_fixed32(bytes.data() + bytes.size() - 4);
  const uint32_t crc = static_cast<uint32_t>(crc32(
      0L, reinterpret_cast<const Bytef*>(bytes.data()), static_cast<uInt>(bytes.size() - 4)));
  if (crc != stored_crc) return bad("tile block checksum mismatch");
  const char* p = bytes.data();
  if (decode_fixed32(p) != kBlockMagic) return bad("bad tile block magic");
  const uint16_t version = decode_fixed16(p + 4);
  if (version != 1 && version != kBlockVersion) return bad("unsupported tile block version");
  const auto codec = static_cast<TileCodec>(static_cast<uint8_t>(p[6]));
  if (codec != TileCodec::kZstd && codec != TileCodec::kZstdQ16) return bad("unknown codec");
  const size_t ncol = static_cast<uint8_t>(p[7]);
  TileKey key{static_cast<int32_t>(decode_fixed32(p + 8)), static_cast<int32_t>(decode_fixed32(p + 12)),
              static_cast<int32_t>(decode_fixed32(p + 16)), static_cast<int32_t>(decode_fixed32(p + 20))};
  if (key != expected_key) {
    return bad("tile block holds " + key.to_string() + ", manifest says " + expected_key.to_string());
  }
  const size_t n = decode_fixed32(p + 24);
  if (ncol != (version == 1 ? kNumColumnsV1 : kNumColumns)) return bad("unexpected column count");
  if (bytes.size() < kHeader + ncol * 12 + 4) return bad("tile block directory truncated");
  // The directory is checked whole before anything is allocated, so a damaged count
  // cannot ask for more memory than its payloads could hold: zstd expands at most
  // kMaxZstdRatio to 1 (a 4-byte RLE block gives 128 KiB), and each frame states its size.
  constexpr uint64_t kMaxZstdRatio = 32768;
  size_t at = kHeader + ncol * 12;
  for (size_t ci = 0; ci < ncol; ++ci) {
    const char* d = p + kHeader + ci * 12;
    const Column& c = kColumns[ci];
    if (static_cast<uint8_t>(d[0]) != c.id) return bad("unexpected column id");
    const uint64_t raw_size = decode_fixed32(d + 4), comp_size = decode_fixed32(d + 8);
    const uint64_t want = (c.id == 0 && codec == TileCodec::kZstdQ16) ? uint64_t{n} * 6 : uint64_t{n} * c.size;
    if (raw_size != want) return bad("column size does not match surfel count");
    if (at + comp_size > bytes.size() - 4) return bad("column payload truncated");
    if (raw_size > comp_size * kMaxZstdRatio ||
        ZSTD_getFrameContentSize(p + at, comp_size) != static_cast<unsigned long long>(raw_size)) {
      return bad("column payload cannot hold " + std::to_string(n) + " surfels");
    }
    at += comp_size;
  }
  if (at != bytes.size() - 4) return bad("trailing bytes in tile block");
  const size_t base = out->size();
  out->resize(base + n);
  Hypersurfel* s = out->data() + base;
  std::memset(static_cast<void*>(s), 0, n * sizeof(Hypersurfel));
  // The columns, their sizes as the directory (checked above) states them.
  size_t pos = kHeader + ncol * 12;
  for (size_t ci = 0; ci < ncol; ++ci) {
    const char* d = p + kHeader + ci * 12;
    const Column& c = kColumns[ci];
    const size_t raw_size = decode_fixed32(d + 4);
    const size_t comp_size = decode_fixed32(d + 8);
    std::string raw(raw_size, '\0');
    size_t z = ZSTD_decompressDCtx(decompress_context(), raw.data(), raw.size(), p + pos, comp_size);
    if (ZSTD_isError(z) || z != raw_size) return bad("column does not decompress");
    if (c.id == 0 && codec == TileCodec::kZstdQ16) {
      scatter_q16(raw, n, grid, key, s);
    } else {
      scatter_shuffled(raw, n, c, s);
      if (c.delta) delta_decode(s, n);
    }
    pos += comp_size;
  }
  for (size_t i = 0; i < n; ++i) derive_normal(&s[i]);  // not stored: see hypersurfel.h
  if (version == 1) {
    for (size_t i = 0; i < n; ++i) s[i].id = legacy_sample_id(s[i]);
  }
  return Status::ok();
}

}  // namespace hv
