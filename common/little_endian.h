#pragma once
// Little-endian integers in byte buffers (the model file and the camera recordings are both
// little endian), independent of the host's byte order and of alignment. B is uint8_t or
// std::byte.
#include <cstdint>

namespace dfgap {

template <class B>
uint32_t load_le32(const B* p) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<uint32_t>(static_cast<uint8_t>(p[i])) << (8 * i);
  return v;
}

template <class B>
uint64_t load_le64(const B* p) {
  return static_cast<uint64_t>(load_le32(p + 4)) << 32 | load_le32(p);
}

template <class B>
void store_le32(B* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<B>(static_cast<uint8_t>(v >> (8 * i)));
}

template <class B>
void store_le64(B* p, uint64_t v) {
  store_le32(p, static_cast<uint32_t>(v));
  store_le32(p + 4, static_cast<uint32_t>(v >> 32));
}

}  // namespace dfgap
