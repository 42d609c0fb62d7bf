#pragma once
// The tile codec's byte shuffle (docs/format/store.md, "Columns"): `count` scalars of W
// bytes, byte b of scalar j at in[W * j + b], to out[b * count + j] (so that like bytes,
// exponents with exponents, lie together for zstd), and back. With SSE2 (every x86-64)
// sixteen scalars at a time by byte unpacks (unshuffle) and even/odd packs (shuffle),
// the rest one at a time; the bytes are the same either way
// (tests/store/byte_shuffle_test.cpp checks both against the scalar loops).
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace hv {
namespace shuffle_detail {

template <size_t W>
using Scalar = std::conditional_t<W == 2, uint16_t, std::conditional_t<W == 4, uint32_t, uint64_t>>;

// Scalars [from, count) one at a time.
template <size_t W>
void shuffle_tail(const char* in, size_t from, size_t count, char* out) {
  auto* p = reinterpret_cast<uint8_t*>(out);
  for (size_t j = from; j < count; ++j) {
    Scalar<W> v;
    std::memcpy(&v, in + W * j, W);
    for (size_t b = 0; b < W; ++b) p[b * count + j] = static_cast<uint8_t>(v >> (8 * b));
  }
}

template <size_t W>
void unshuffle_tail(const char* in, size_t from, size_t count, char* out) {
  const auto* p = reinterpret_cast<const uint8_t*>(in);
  for (size_t j = from; j < count; ++j) {
    Scalar<W> v = 0;
    for (size_t b = 0; b < W; ++b) v |= static_cast<Scalar<W>>(p[b * count + j]) << (8 * b);
    std::memcpy(out + W * j, &v, W);
  }
}

#if defined(__SSE2__)
inline __m128i load(const void* p) { return _mm_loadu_si128(static_cast<const __m128i*>(p)); }
inline void store(void* p, __m128i v) { _mm_storeu_si128(static_cast<__m128i*>(p), v); }
// The even and the odd bytes of a then b.
inline void split(__m128i a, __m128i b, __m128i* even, __m128i* odd) {
  const __m128i low = _mm_set1_epi16(0x00ff);
  *even = _mm_packus_epi16(_mm_and_si128(a, low), _mm_and_si128(b, low));
  *odd = _mm_packus_epi16(_mm_srli_epi16(a, 8), _mm_srli_epi16(b, 8));
}

// Sixteen scalars at a time from the first; returns the first scalar not done.
template <size_t W>
size_t shuffle_sse2(const char* in, size_t count, char* out) {
  char* o[W];
  for (size_t b = 0; b < W; ++b) o[b] = out + b * count;
  size_t j = 0;
  for (; j + 16 <= count; j += 16) {
    const char* q = in + W * j;
    if constexpr (W == 2) {
      __m128i e, d;
      split(load(q), load(q + 16), &e, &d);
      store(o[0] + j, e), store(o[1] + j, d);
    } else if constexpr (W == 4) {
      __m128i e0, d0, e1, d1, p[4];
      split(load(q), load(q + 16), &e0, &d0);       // bytes 0, 2 / 1, 3 of scalars 0-7
      split(load(q + 32), load(q + 48), &e1, &d1);  // of 8-15
      split(e0, e1, &p[0], &p[2]);
      split(d0, d1, &p[1], &p[3]);
      for (int b = 0; b < 4; ++b) store(o[b] + j, p[b]);
    } else {
      __m128i e[4], d[4], ee[2], ed[2], de[2], dd[2], p[8];
      for (int k = 0; k < 4; ++k)
        split(load(q + 32 * k), load(q + 32 * k + 16), &e[k], &d[k]);  // 0 2 4 6 / 1 3 5 7
      for (int k = 0; k < 2; ++k) {
        split(e[2 * k], e[2 * k + 1], &ee[k], &ed[k]);  // 0 4 / 2 6
        split(d[2 * k], d[2 * k + 1], &de[k], &dd[k]);  // 1 5 / 3 7
      }
      split(ee[0], ee[1], &p[0], &p[4]);
      split(ed[0], ed[1], &p[2], &p[6]);
      split(de[0], de[1], &p[1], &p[5]);
      split(dd[0], dd[1], &p[3], &p[7]);
      for (int b = 0; b < 8; ++b) store(o[b] + j, p[b]);
    }
  }
  return j;
}

template <size_t W>
size_t unshuffle_sse2(const char* in, size_t count, char* out) {
  const char* i[W];
  for (size_t b = 0; b < W; ++b) i[b] = in + b * count;
  size_t j = 0;
  for (; j + 16 <= count; j += 16) {
    char* q = out + W * j;
    if constexpr (W == 2) {
      const __m128i b0 = load(i[0] + j), b1 = load(i[1] + j);
      store(q, _mm_unpacklo_epi8(b0, b1)), store(q + 16, _mm_unpackhi_epi8(b0, b1));
    } else if constexpr (W == 4) {
      const __m128i b0 = load(i[0] + j), b1 = load(i[1] + j), b2 = load(i[2] + j),
                    b3 = load(i[3] + j);
      const __m128i lo01 = _mm_unpacklo_epi8(b0, b1),
                    hi01 = _mm_unpackhi_epi8(b0, b1);  // scalars 0-7 / 8-15
      const __m128i lo23 = _mm_unpacklo_epi8(b2, b3), hi23 = _mm_unpackhi_epi8(b2, b3);
      store(q, _mm_unpacklo_epi16(lo01, lo23)), store(q + 16, _mm_unpackhi_epi16(lo01, lo23));
      store(q + 32, _mm_unpacklo_epi16(hi01, hi23)), store(q + 48, _mm_unpackhi_epi16(hi01, hi23));
    } else {
      __m128i b[8], h[8], w[8];  // bytes; 16-bit pairs (0-7 then 8-15 of each pair); 32-bit quads
      for (int k = 0; k < 8; ++k) b[k] = load(i[k] + j);
      for (int k = 0; k < 4; ++k) {
        h[2 * k] = _mm_unpacklo_epi8(b[2 * k], b[2 * k + 1]);
        h[2 * k + 1] = _mm_unpackhi_epi8(b[2 * k], b[2 * k + 1]);
      }
      for (int k = 0; k < 2;
           ++k) {  // bytes 0-3 (k = 0) and 4-7 (k = 1) of scalars 0-3, 4-7, 8-11, 12-15
        w[4 * k] = _mm_unpacklo_epi16(h[4 * k], h[4 * k + 2]);
        w[4 * k + 1] = _mm_unpackhi_epi16(h[4 * k], h[4 * k + 2]);
        w[4 * k + 2] = _mm_unpacklo_epi16(h[4 * k + 1], h[4 * k + 3]);
        w[4 * k + 3] = _mm_unpackhi_epi16(h[4 * k + 1], h[4 * k + 3]);
      }
      for (int g = 0; g < 4; ++g) {  // scalars 4g .. 4g + 3
        store(q + 32 * g, _mm_unpacklo_epi32(w[g], w[4 + g]));
        store(q + 32 * g + 16, _mm_unpackhi_epi32(w[g], w[4 + g]));
      }
    }
  }
  return j;
}
#else
template <size_t W>
size_t shuffle_sse2(const char*, size_t, char*) {
  return 0;
}
template <size_t W>
size_t unshuffle_sse2(const char*, size_t, char*) {
  return 0;
}
#endif

}  // namespace shuffle_detail

template <size_t W>
void shuffle(const char* in, size_t count, char* out) {
  static_assert(W == 1 || W == 2 || W == 4 || W == 8);
  if constexpr (W == 1) {
    std::memcpy(out, in, count);
  } else {
    shuffle_detail::shuffle_tail<W>(in, shuffle_detail::shuffle_sse2<W>(in, count, out), count,
                                    out);
  }
}

template <size_t W>
void unshuffle(const char* in, size_t count, char* out) {
  static_assert(W == 1 || W == 2 || W == 4 || W == 8);
  if constexpr (W == 1) {
    std::memcpy(out, in, count);
  } else {
    shuffle_detail::unshuffle_tail<W>(in, shuffle_detail::unshuffle_sse2<W>(in, count, out), count,
                                      out);
  }
}

}  // namespace hv
