#pragma once
// The rotation from the pose net's x-axis and y-axis branches (rotation.gram_schmidt, Zhou et
// al.'s 6D representation): x = a1 / |a1|, y = normalise(a2 - (x . a2) x), z = x cross y.
namespace dfgap::engine::detect {

// r (3 x 3, row-major) with columns x, y, z; norms clamped below at eps as the reference does,
// so degenerate inputs give zero columns rather than NaN.
void gram_schmidt(const float* a1, const float* a2, float* r, float eps = 1e-8f);

}  // namespace dfgap::engine::detect
