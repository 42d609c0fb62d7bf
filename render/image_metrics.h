#pragma once
// Picture-quality figures of a render against a reference image: what the quality
// benchmark (hv_bench --workloads quality) and the render tests report. 8-bit RGB
// images are interleaved, row by row; masks hold one byte a pixel (non-zero: compared).
#include <cstdint>
#include <vector>

#include "render/image.h"

namespace hv {

// The frame as 8-bit straight sRGB RGB (Image::srgb8 of every pixel).
std::vector<uint8_t> to_srgb8_rgb(const Image& image);

// PSNR over the masked pixels' RGB values (peak 255); 0 with no pixel, 99 when equal.
double psnr_rgb8(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b,
                 const std::vector<uint8_t>& mask);

// SSIM (Wang et al. 2004; 11x11 Gaussian, sigma 1.5) on luma (0.299, 0.587, 0.114),
// each window's statistics weighted over the masked pixels only, averaged over them.
double masked_ssim(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b,
                   const std::vector<uint8_t>& mask, int width, int height);

}  // namespace hv
