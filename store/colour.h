#pragma once
// sRGB <-> linear light for the 8-bit colours hypersurfels carry (IEC 61966-2-1 curve).
// Part of the data model: ingest, compositing and rendering all convert through these.

#include <cstdint>

namespace hv {

float srgb_to_linear(uint8_t v);
uint8_t linear_to_srgb8(float v);  // clamped to [0, 1], rounded

}  // namespace hv
