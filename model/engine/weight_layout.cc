#include "model/engine/weight_layout.h"

#include <cstring>

namespace dfgap::engine {

Shape ohwi_shape(const Shape& oihw) { return Shape{oihw[0], oihw[2], oihw[3], oihw[1]}; }

int ohwi_axis(int oihw_axis) {
  constexpr int kTo[4] = {0, 3, 1, 2};
  return oihw_axis >= 0 && oihw_axis < 4 ? kTo[oihw_axis] : oihw_axis;
}

void oihw_to_ohwi(const void* src, void* dst, const Shape& oihw, size_t element_size) {
  const auto O = static_cast<size_t>(oihw[0]), I = static_cast<size_t>(oihw[1]);
  const auto H = static_cast<size_t>(oihw[2]), W = static_cast<size_t>(oihw[3]);
  if (O * I * H * W == 0) return;  // (and no loop over a huge dimension of an empty tensor)
  const auto* s = static_cast<const unsigned char*>(src);
  auto* d = static_cast<unsigned char*>(dst);
  for (size_t o = 0; o < O; ++o)
    for (size_t i = 0; i < I; ++i)
      for (size_t h = 0; h < H; ++h)
        for (size_t w = 0; w < W; ++w)
          std::memcpy(d + (((o * H + h) * W + w) * I + i) * element_size,
                      s + (((o * I + i) * H + h) * W + w) * element_size, element_size);
}

}  // namespace dfgap::engine
