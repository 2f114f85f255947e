#pragma once
// Bilinear samples of a feature map at crop-normalised keypoints: losses.sample_map, i.e.
// F.grid_sample(mode="bilinear", padding_mode="zeros", align_corners=False) at 2 p - 1.
namespace dfgap::engine::detect {

// map (h, w, c) NHWC; points (n, 2) as (x, y) in [0, 1] (outside: taps beyond the map count as
// zero); out (n, c).
void sample_map(const float* map, int h, int w, int c, const float* points, int n, float* out);

}  // namespace dfgap::engine::detect
