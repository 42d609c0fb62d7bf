// Packed block lists: docs/format/store.md, "Block lists".
#include "store/src/block_list.h"

#include <zstd.h>

#include <array>
#include <cstring>

#include "store/src/coding.h"

namespace hv {
namespace {

constexpr char kBase64[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

std::string base64_encode(const std::string& in) {
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  for (size_t i = 0; i < in.size(); i += 3) {
    const size_t n = std::min<size_t>(3, in.size() - i);
    uint32_t v = 0;
    for (size_t k = 0; k < 3; ++k) v = v << 8 | (k < n ? static_cast<uint8_t>(in[i + k]) : 0u);
    for (size_t k = 0; k < 4; ++k) out.push_back(k <= n ? kBase64[(v >> (18 - 6 * k)) & 63] : '=');
  }
  return out;
}

bool base64_decode(const std::string& in, std::string* out) {
  static const std::array<int8_t, 256> value = [] {
    std::array<int8_t, 256> t{};
    t.fill(-1);
    for (int i = 0; i < 64; ++i) t[static_cast<uint8_t>(kBase64[i])] = static_cast<int8_t>(i);
    return t;
  }();
  if (in.size() % 4) return false;
  out->clear();
  out->reserve(in.size() / 4 * 3);
  for (size_t i = 0; i < in.size(); i += 4) {
    uint32_t v = 0;
    int pad = 0;
    for (size_t k = 0; k < 4; ++k) {
      const char c = in[i + k];
      if (c == '=' && i + 4 == in.size() && k >= 2) {
        ++pad;
        v <<= 6;
        continue;
      }
      const int8_t x = value[static_cast<uint8_t>(c)];
      if (x < 0 || pad) return false;
      v = v << 6 | static_cast<uint32_t>(x);
    }
    for (int k = 0; k < 3 - pad; ++k) out->push_back(static_cast<char>(v >> (16 - 8 * k)));
  }
  return true;
}

// Zigzag deltas at a field's own width (modulo 2^(8 width)), so every value comes back.
uint64_t delta_code(uint64_t v, uint64_t prev, size_t width) {
  return width == 4 ? zigzag32(static_cast<uint32_t>(v - prev)) : zigzag64(v - prev);
}
uint64_t delta_value(uint64_t z, uint64_t prev, size_t width) {
  return width == 4 ? static_cast<uint32_t>(prev + unzigzag32(static_cast<uint32_t>(z)))
                    : prev + unzigzag64(z);
}

// The fields of a reference, in column order: width in bytes and whether deltas are kept.
struct Field {
  size_t width;
  bool delta;
};
constexpr Field kFields[] = {
    {8, true},  {8, true},                           // segment, offset
    {4, false}, {4, false},                          // size, count
    {4, true},  {4, true},  {4, true},  {4, true},   // key x, y, z, t
    {4, false}, {4, false}, {4, false}, {4, false},  // bounds lo (f32 bits)
    {4, false}, {4, false}, {4, false}, {4, false},  // bounds hi
    {4, false},                                      // selection bits
};
constexpr size_t kNumFields = sizeof(kFields) / sizeof(kFields[0]);
constexpr size_t kBytesPerBlock = 76;
constexpr uint32_t kMagic = 0x314c4248;  // "HBL1"

template <class T>
uint64_t bits(T v) {
  uint64_t out = 0;
  std::memcpy(&out, &v, sizeof v);
  return out;
}

uint64_t field(const BlockRef& b, size_t f) {
  switch (f) {
    case 0:
      return b.segment;
    case 1:
      return b.offset;
    case 2:
      return b.size;
    case 3:
      return b.count;
    case 4:
      return static_cast<uint32_t>(b.key.x);
    case 5:
      return static_cast<uint32_t>(b.key.y);
    case 6:
      return static_cast<uint32_t>(b.key.z);
    case 7:
      return static_cast<uint32_t>(b.key.t);
    case 16:
      return b.selection_bits;
    default:
      return f < 12 ? bits(b.bounds.lo[f - 8]) : bits(b.bounds.hi[f - 12]);
  }
}

void set_field(BlockRef* b, size_t f, uint64_t v) {
  switch (f) {
    case 0:
      b->segment = v;
      break;
    case 1:
      b->offset = v;
      break;
    case 2:
      b->size = static_cast<uint32_t>(v);
      break;
    case 3:
      b->count = static_cast<uint32_t>(v);
      break;
    case 4:
      b->key.x = static_cast<int32_t>(static_cast<uint32_t>(v));
      break;
    case 5:
      b->key.y = static_cast<int32_t>(static_cast<uint32_t>(v));
      break;
    case 6:
      b->key.z = static_cast<int32_t>(static_cast<uint32_t>(v));
      break;
    case 7:
      b->key.t = static_cast<int32_t>(static_cast<uint32_t>(v));
      break;
    case 16:
      b->selection_bits = static_cast<uint32_t>(v);
      break;
    default: {
      const auto u = static_cast<uint32_t>(v);
      std::memcpy(f < 12 ? &b->bounds.lo[f - 8] : &b->bounds.hi[f - 12], &u, 4);
    }
  }
}

}  // namespace

std::string pack_block_list(const std::vector<BlockRef>& blocks) {
  const size_t n = blocks.size();
  std::string raw(n * kBytesPerBlock, '\0');
  size_t at = 0;
  for (size_t f = 0; f < kNumFields; ++f) {
    const Field& fd = kFields[f];
    uint64_t prev = 0;
    for (size_t i = 0; i < n; ++i) {
      const uint64_t v = field(blocks[i], f);
      const uint64_t x = fd.delta ? delta_code(v, prev, fd.width) : v;
      prev = v;
      for (size_t b = 0; b < fd.width; ++b)
        raw[at + b * n + i] = static_cast<char>(x >> (8 * b));  // shuffled
    }
    at += fd.width * n;
  }
  std::string out;
  put_fixed32(&out, kMagic);
  put_fixed32(&out, static_cast<uint32_t>(n));
  std::string z(ZSTD_compressBound(raw.size()), '\0');
  const size_t zn = ZSTD_compress(z.data(), z.size(), raw.data(), raw.size(), 3);
  z.resize(ZSTD_isError(zn) ? 0 : zn);
  out += z;
  return base64_encode(out);
}

bool block_list_count(const std::string& text, uint64_t* n) {
  std::string head;
  if (text.size() < 12 || !base64_decode(text.substr(0, 12), &head) ||
      decode_fixed32(head.data()) != kMagic)
    return false;
  *n = decode_fixed32(head.data() + 4);
  return true;
}

Status unpack_block_list(const std::string& text, std::vector<BlockRef>* out) {
  auto bad = [&](const std::string& why) { return Status::corruption("the block list " + why); };
  std::string bytes;
  if (!base64_decode(text, &bytes)) return bad("is not base64");
  if (bytes.size() < 8 || decode_fixed32(bytes.data()) != kMagic) return bad("has a bad header");
  const uint64_t n = decode_fixed32(bytes.data() + 4);
  const uint64_t raw_size = n * kBytesPerBlock;
  const char* z = bytes.data() + 8;
  const size_t zn = bytes.size() - 8;
  if (ZSTD_getFrameContentSize(z, zn) != raw_size || raw_size > zn * 32768ull)
    return bad("has a bad size");
  std::string raw(raw_size, '\0');
  const size_t got = ZSTD_decompress(raw.data(), raw.size(), z, zn);
  if (ZSTD_isError(got) || got != raw_size) return bad("does not decompress");
  const size_t base = out->size();
  out->resize(base + n);
  size_t at = 0;
  for (size_t f = 0; f < kNumFields; ++f) {
    const Field& fd = kFields[f];
    uint64_t prev = 0;
    for (size_t i = 0; i < n; ++i) {
      uint64_t x = 0;
      for (size_t b = 0; b < fd.width; ++b)
        x |= static_cast<uint64_t>(static_cast<uint8_t>(raw[at + b * n + i])) << (8 * b);
      const uint64_t v = fd.delta ? delta_value(x, prev, fd.width) : x;
      prev = v;
      set_field(&(*out)[base + i], f, v);
    }
    at += fd.width * n;
  }
  return Status::ok();
}

}  // namespace hv
