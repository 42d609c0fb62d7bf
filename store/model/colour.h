#pragma once
// sRGB <-> linear light for the 8-bit colours hypersurfels carry (IEC 61966-2-1 curve).
// Part of the data model: ingest, compositing and rendering all convert through these.

#include <cstdint>

namespace hv {

float srgb_to_linear(uint8_t v);
const float* srgb_to_linear_table();  // the same 256 floats, srgb_to_linear(v) = table[v], for
                                      // loops over samples
float srgb_decode(
    float encoded);  // the curve on a 0..1 value (srgb_to_linear(v) is srgb_decode(v / 255))
uint8_t linear_to_srgb8(float v);  // clamped to [0, 1], rounded (by tables: the curve's code)
uint8_t linear_to_srgb8_by_curve(float v);  // the same through the curve itself (pow a call)

}  // namespace hv
