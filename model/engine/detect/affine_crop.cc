#include "model/engine/detect/affine_crop.h"

#include <array>
#include <cmath>
#include <cstdint>

namespace dfgap::engine::detect {
namespace {

constexpr int kInterBits = 5;  // OpenCV's INTER_BITS: positions in 1/32 pixel
constexpr int kTab = 1 << kInterBits;
constexpr int kAbBits = 10;  // AB_BITS: the map's coordinates are scaled by 1024 first
constexpr int kAbScale = 1 << kAbBits;
constexpr int kRoundDelta = kAbScale / kTab / 2;
constexpr int kCoefBits = 15;  // INTER_REMAP_COEF_BITS
constexpr int kCoefScale = 1 << kCoefBits;

// OpenCV's saturate_cast<int>(double): round half to even.
int round_int(double v) { return static_cast<int>(std::nearbyint(v)); }

// OpenCV's saturate_cast<short> (the map stores source pixels as int16, CV_16SC2).
int saturate_short(int v) { return v < -32768 ? -32768 : (v > 32767 ? 32767 : v); }

// The fixed-point bilinear weights at 1/32 pixel that warpAffine's INTER_LINEAR uses: entry
// (fy * 32 + fx) holds the taps (x, y), (x + 1, y), (x, y + 1), (x + 1, y + 1), each the product
// of the 1-D weights rounded to units of 2^-15 (a weight of 1 saturates to 32767, as int16).
// Tested bit for bit against cv::warpAffine (affine_crop_test.cc).
struct BilinearTable {
  std::array<std::array<int16_t, 4>, kTab * kTab> w{};
  BilinearTable() {
    for (int i = 0; i < kTab; ++i)
      for (int j = 0; j < kTab; ++j) {
        const float y = static_cast<float>(i) * (1.0f / kTab), x = static_cast<float>(j) * (1.0f / kTab);
        const float vy[2] = {1.0f - y, y}, vx[2] = {1.0f - x, x};
        std::array<int16_t, 4>& e = w[static_cast<size_t>(i * kTab + j)];
        for (int k1 = 0; k1 < 2; ++k1)
          for (int k2 = 0; k2 < 2; ++k2) {
            const float v = vy[k1] * vx[k2];
            // saturate_cast<short>: the weight 1 (2^15) is stored as 32767
            e[static_cast<size_t>(k1 * 2 + k2)] =
                static_cast<int16_t>(saturate_short(round_int(static_cast<double>(v * kCoefScale))));
          }
      }
  }
};

}  // namespace

void affine_crop(const uint8_t* src, int h, int w, int channels, double s, double ou, double ov, int size,
                 uint8_t* dst) {
  static const BilinearTable table;
  const auto step = static_cast<int64_t>(w) * channels;
  for (int b = 0; b < size; ++b) {
    const int x0 = round_int(ou * kAbScale) + kRoundDelta;  // M[1] * b = 0
    const int y0 = round_int((s * b + ov) * kAbScale) + kRoundDelta;
    for (int a = 0; a < size; ++a) {
      const int xf = (x0 + round_int(s * a * kAbScale)) >> (kAbBits - kInterBits);
      const int yf = y0 >> (kAbBits - kInterBits);  // M[3] * a = 0
      const int sx = saturate_short(xf >> kInterBits), sy = saturate_short(yf >> kInterBits);
      const std::array<int16_t, 4>& wt = table.w[static_cast<size_t>((yf & (kTab - 1)) * kTab + (xf & (kTab - 1)))];
      uint8_t* out = dst + (static_cast<int64_t>(b) * size + a) * channels;
      if (sx >= w || sx + 1 < 0 || sy >= h || sy + 1 < 0) {
        for (int c = 0; c < channels; ++c) out[c] = 0;
        continue;
      }
      const bool x_in = sx >= 0, x1_in = sx + 1 < w, y_in = sy >= 0, y1_in = sy + 1 < h;
      for (int c = 0; c < channels; ++c) {
        auto tap = [&](bool in, int x, int y) -> int {
          return in ? src[static_cast<int64_t>(y) * step + static_cast<int64_t>(x) * channels + c] : 0;
        };
        const int v = tap(x_in && y_in, sx, sy) * wt[0] + tap(x1_in && y_in, sx + 1, sy) * wt[1] +
                      tap(x_in && y1_in, sx, sy + 1) * wt[2] + tap(x1_in && y1_in, sx + 1, sy + 1) * wt[3];
        const int r = (v + (1 << (kCoefBits - 1))) >> kCoefBits;
        out[c] = static_cast<uint8_t>(r < 0 ? 0 : (r > 255 ? 255 : r));
      }
    }
  }
}

}  // namespace dfgap::engine::detect
