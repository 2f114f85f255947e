#pragma once
// The pose branch's keypoint encoding features (encoding.py, eqs 15-18, the "sh" kind the
// configs use): spherical coordinates, Gaussian radial basis functions of the radius and the
// 16 real spherical harmonics up to degree 3. The linear maps of eqs 17 and 19 are dense.
namespace dfgap::engine::detect {

inline constexpr int kShMaxDegree = 3;
inline constexpr int kNumSh = (kShMaxDegree + 1) * (kShMaxDegree + 1);

struct Spherical {
  float rho, theta, phi;
};

// spherical_coordinates: rho = sqrt(|p|^2 + 1e-9), theta = acos(clamp(z / rho, -1, 1)),
// phi = atan2(y, x).
Spherical spherical_coordinates(const float* p);

// torch.linspace(lo, hi, n) in float32: the RBF centres.
void rbf_centers(float lo, float hi, int n, float* centers);

// rbf: exp(-(rho - c_i)^2 / (2 sigma^2)) for the n centres.
void rbf(float rho, const float* centers, int n, float sigma, float* out);

// real_spherical_harmonics: kNumSh values ordered by l, then m = -l..l, of cos(theta)
// (with encoding.py's pole guard: sqrt(max(1 - x^2, 1e-12)) in the Legendre terms).
void real_spherical_harmonics(float theta, float phi, float* out);

}  // namespace dfgap::engine::detect
