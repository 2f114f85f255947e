#pragma once
// The bilinear crop warp crop.py specifies, cv::warpAffine(src, M = [[s, 0, ou], [0, s, ov]],
// (size, size), INTER_LINEAR | WARP_INVERSE_MAP, BORDER_CONSTANT, 0) on uint8 images, in our own
// code so that it allocates nothing (OpenCV 4.6's call makes 36 heap calls inside itself). Bit
// for bit OpenCV's arithmetic: source positions in 1/32 pixel (coordinates scaled by 1024 and
// rounded, then shifted), 15-bit fixed-point bilinear weights from OpenCV's table (including
// its sum correction), taps outside the image read as 0, a pixel whose four taps are all
// outside is 0.
#include <cstdint>

namespace dfgap::engine::detect {

// src (h, w, channels) uint8, channels 1..4; dst (size, size, channels): dst pixel (a, b)
// samples src at (s a + ou, s b + ov).
void affine_crop(const uint8_t* src, int h, int w, int channels, double s, double ou, double ov, int size,
                 uint8_t* dst);

}  // namespace dfgap::engine::detect
