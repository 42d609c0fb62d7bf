// A tile's blocks, coded (store/tile_blocks.h). Every difference is taken modulo the
// field's width and zigzagged, so any values round-trip; the predictions only decide
// how many bytes they take.
#include "store/tile_blocks.h"

#include <cstring>
#include <string>

#include "store/src/coding.h"

namespace hv {
namespace {

uint32_t bits(float f) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  return u;
}
float from_bits(uint32_t u) {
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}

void put_varint(std::string* out, uint64_t v) {
  while (v >= 0x80) {
    out->push_back(static_cast<char>(v | 0x80));
    v >>= 7;
  }
  out->push_back(static_cast<char>(v));
}
uint64_t get_varint(const uint8_t** p) {
  uint64_t v = 0;
  for (int shift = 0;; shift += 7) {
    const uint8_t b = *(*p)++;
    v |= static_cast<uint64_t>(b & 0x7f) << shift;
    if (!(b & 0x80)) return v;
  }
}

// The predictions, shared by the coder and the decoder: the offset from where the block
// before ends (in the same segment), time's low bound from the two blocks before (a
// block a frame: equal steps), its high bound at the block before's extent, and every
// other field from the block before.
uint64_t offset_base(const TileBlock& b, const TileBlock& prev) {
  return b.segment == prev.segment ? prev.offset + prev.size : 0;
}
uint32_t t_lo_guess(const TileBlock& prev, uint32_t prev_t) { return 2 * bits(prev.bounds.lo[3]) - prev_t; }
uint32_t t_hi_guess(uint32_t t_lo, const TileBlock& prev) {
  return t_lo + (bits(prev.bounds.hi[3]) - bits(prev.bounds.lo[3]));
}

}  // namespace

TileBlocks::TileBlocks(const std::vector<TileBlock>& blocks) {
  std::string out;
  out.reserve(blocks.size() * 32);
  TileBlock prev{0, 0, 0, 0, 0, {}};
  for (int a = 0; a < 4; ++a) prev.bounds.lo[a] = prev.bounds.hi[a] = 0;
  uint32_t prev_t = 0;
  for (size_t i = 0; i < blocks.size(); ++i) {
    const TileBlock& b = blocks[i];
    put_varint(&out, zigzag32(b.segment - prev.segment));
    put_varint(&out, zigzag64(b.offset - offset_base(b, prev)));
    put_varint(&out, zigzag32(b.size - prev.size));
    put_varint(&out, zigzag32(b.count - prev.count));
    put_varint(&out, b.selection_bits ^ prev.selection_bits);
    for (int a = 0; a < 3; ++a) {
      put_varint(&out, zigzag32(bits(b.bounds.lo[a]) - bits(prev.bounds.lo[a])));
      put_varint(&out, zigzag32(bits(b.bounds.hi[a]) - bits(prev.bounds.hi[a])));
    }
    const uint32_t t_lo = bits(b.bounds.lo[3]);
    put_varint(&out, zigzag32(t_lo - t_lo_guess(prev, prev_t)));
    put_varint(&out, zigzag32(bits(b.bounds.hi[3]) - t_hi_guess(t_lo, prev)));
    prev_t = i == 0 ? t_lo : bits(prev.bounds.lo[3]);
    prev = b;
  }
  n_ = static_cast<uint32_t>(blocks.size());
  bytes_ = static_cast<uint32_t>(out.size());
  if (bytes_) {
    data_.reset(new uint8_t[bytes_]);
    std::memcpy(data_.get(), out.data(), bytes_);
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
  prev_t_ = i_ == 0 ? bits(cur_.bounds.lo[3]) : bits(prev_.bounds.lo[3]);
  prev_ = cur_;
  if (++i_ < n_) decode();
  return *this;
}

void TileBlocks::iterator::decode() {
  TileBlock& b = cur_;
  b.segment = prev_.segment + unzigzag32(static_cast<uint32_t>(get_varint(&p_)));
  b.offset = offset_base(b, prev_) + unzigzag64(get_varint(&p_));
  b.size = prev_.size + unzigzag32(static_cast<uint32_t>(get_varint(&p_)));
  b.count = prev_.count + unzigzag32(static_cast<uint32_t>(get_varint(&p_)));
  b.selection_bits = prev_.selection_bits ^ static_cast<uint32_t>(get_varint(&p_));
  for (int a = 0; a < 3; ++a) {
    b.bounds.lo[a] = from_bits(bits(prev_.bounds.lo[a]) + unzigzag32(static_cast<uint32_t>(get_varint(&p_))));
    b.bounds.hi[a] = from_bits(bits(prev_.bounds.hi[a]) + unzigzag32(static_cast<uint32_t>(get_varint(&p_))));
  }
  const uint32_t t_lo = t_lo_guess(prev_, prev_t_) + unzigzag32(static_cast<uint32_t>(get_varint(&p_)));
  b.bounds.lo[3] = from_bits(t_lo);
  b.bounds.hi[3] = from_bits(t_hi_guess(t_lo, prev_) + unzigzag32(static_cast<uint32_t>(get_varint(&p_))));
}

}  // namespace hv
