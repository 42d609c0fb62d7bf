#pragma once
// Texture filtering shared by the media inserters (media_quad.cpp, media_mesh.cpp),
// internal to ops/: an 8-bit sRGB image in linear light, averaged over a pixel box.
#include <Eigen/Core>
#include <vector>

#include "ops/media.h"

namespace hv {

// The image in linear light, 3 floats per pixel.
std::vector<float> linear_pixels(const RgbImage& img);

// The image's mean linear colour over the pixel box [x0, x1) x [y0, y1) (pixel units,
// fractional pixels weighted by their overlap, edges clamped); bilinear at the centre
// when the box is smaller than a pixel.
Eigen::Vector3f box_average(const RgbImage& img, const std::vector<float>& lin, double x0,
                            double x1, double y0, double y1);

}  // namespace hv
