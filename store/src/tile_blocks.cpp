// A tile's blocks, coded (store/tile_blocks.h). Every difference is taken modulo the
// field's width and zigzagged, so any values round-trip; the predictions only decide
// how many bytes they take.
#include "store/tile_blocks.h"

#include <cstring>

#include "store/src/coding.h"

namespace hv {
namespace {

// LEB128 into a buffer with room for it (10 bytes at most).
inline uint8_t* put_varint(uint8_t* p, uint64_t v) {
  while (v >= 0x80) {
    *p++ = static_cast<uint8_t>(v | 0x80);
    v >>= 7;
  }
  *p++ = static_cast<uint8_t>(v);
  return p;
}
inline uint64_t get_varint(const uint8_t*& p) {
  uint64_t b = *p++;
  if (b < 0x80) return b;  // most fields: one byte
  uint64_t v = b & 0x7f;
  for (int shift = 7;; shift += 7) {
    b = *p++;
    v |= (b & 0x7f) << shift;
    if (b < 0x80) return v;
  }
}
inline uint32_t get_delta32(const uint8_t*& p) {
  return unzigzag32(static_cast<uint32_t>(get_varint(p)));
}

// The predictions, shared by the coder and the decoder: the offset from where the block
// before ends (in the same segment), time's low bound from the two blocks before (a
// block a frame: equal steps), its high bound at the block before's extent, and every
// other field from the block before.
uint64_t offset_base(const TileBlock& b, const TileBlock& prev) {
  return b.segment == prev.segment ? prev.offset + prev.size : 0;
}
uint32_t t_lo_guess(const TileBlock& prev, uint32_t prev_t) {
  return 2 * float_bits(prev.bounds.lo[3]) - prev_t;
}
uint32_t t_hi_guess(uint32_t t_lo, const TileBlock& prev) {
  return t_lo + (float_bits(prev.bounds.hi[3]) - float_bits(prev.bounds.lo[3]));
}

}  // namespace

TileBlocks::TileBlocks(const std::vector<TileBlock>& blocks) {
  constexpr size_t kMostBytesABlock = 13 * 10;
  std::unique_ptr<uint8_t[]> buf(new uint8_t[blocks.size() * kMostBytesABlock]);
  uint8_t* p = buf.get();
  TileBlock prev{0, 0, 0, 0, 0, {}};
  for (int a = 0; a < 4; ++a) prev.bounds.lo[a] = prev.bounds.hi[a] = 0;
  uint32_t prev_t = 0;
  for (size_t i = 0; i < blocks.size(); ++i) {
    const TileBlock& b = blocks[i];
    p = put_varint(p, zigzag32(b.segment - prev.segment));
    p = put_varint(p, zigzag64(b.offset - offset_base(b, prev)));
    p = put_varint(p, zigzag32(b.size - prev.size));
    p = put_varint(p, zigzag32(b.count - prev.count));
    p = put_varint(p, b.selection_bits ^ prev.selection_bits);
    for (int a = 0; a < 3; ++a) {
      p = put_varint(p, zigzag32(float_bits(b.bounds.lo[a]) - float_bits(prev.bounds.lo[a])));
      p = put_varint(p, zigzag32(float_bits(b.bounds.hi[a]) - float_bits(prev.bounds.hi[a])));
    }
    const uint32_t t_lo = float_bits(b.bounds.lo[3]);
    p = put_varint(p, zigzag32(t_lo - t_lo_guess(prev, prev_t)));
    p = put_varint(p, zigzag32(float_bits(b.bounds.hi[3]) - t_hi_guess(t_lo, prev)));
    prev_t = i == 0 ? t_lo : float_bits(prev.bounds.lo[3]);
    prev = b;
  }
  n_ = static_cast<uint32_t>(blocks.size());
  bytes_ = static_cast<uint32_t>(p - buf.get());
  if (bytes_) {
    data_.reset(new uint8_t[bytes_]);
    std::memcpy(data_.get(), buf.get(), bytes_);
  }
}

TileBlocks::TileBlocks(const TileBlocks& o) : bytes_(o.bytes_), n_(o.n_) {
  if (bytes_) {
    data_.reset(new uint8_t[bytes_]);
    std::memcpy(data_.get(), o.data_.get(), bytes_);
  }
}

TileBlocks& TileBlocks::operator=(const TileBlocks& o) {
  if (this != &o) *this = TileBlocks(o);
  return *this;
}

std::vector<TileBlock> TileBlocks::to_vector() const {
  std::vector<TileBlock> v;
  v.reserve(n_);
  for (const TileBlock& b : *this) v.push_back(b);
  return v;
}

TileBlocks::iterator::iterator(const uint8_t* p, uint32_t i, uint32_t n) : p_(p), i_(i), n_(n) {
  prev_ = TileBlock{0, 0, 0, 0, 0, {}};
  for (int a = 0; a < 4; ++a) prev_.bounds.lo[a] = prev_.bounds.hi[a] = 0;
  if (i_ < n_) decode();
}

TileBlocks::iterator& TileBlocks::iterator::operator++() {
  prev_t_ = i_ == 0 ? float_bits(cur_.bounds.lo[3]) : float_bits(prev_.bounds.lo[3]);
  prev_ = cur_;
  if (++i_ < n_) decode();
  return *this;
}

void TileBlocks::iterator::decode() {
  const uint8_t* p = p_;
  TileBlock& b = cur_;
  b.segment = prev_.segment + get_delta32(p);
  b.offset = offset_base(b, prev_) + unzigzag64(get_varint(p));
  b.size = prev_.size + get_delta32(p);
  b.count = prev_.count + get_delta32(p);
  b.selection_bits = prev_.selection_bits ^ static_cast<uint32_t>(get_varint(p));
  for (int a = 0; a < 3; ++a) {
    b.bounds.lo[a] = bits_float(float_bits(prev_.bounds.lo[a]) + get_delta32(p));
    b.bounds.hi[a] = bits_float(float_bits(prev_.bounds.hi[a]) + get_delta32(p));
  }
  const uint32_t t_lo = t_lo_guess(prev_, prev_t_) + get_delta32(p);
  b.bounds.lo[3] = bits_float(t_lo);
  b.bounds.hi[3] = bits_float(t_hi_guess(t_lo, prev_) + get_delta32(p));
  p_ = p;
}

}  // namespace hv
