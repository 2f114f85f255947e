#pragma once
// CRC-32 as zlib's crc32() computes it (CRC-32/ISO-HDLC), which the model file and the camera
// recordings both specify. crc32_z takes a size_t length, so any buffer goes in one call.
#include <zlib.h>

#include <cstddef>
#include <cstdint>
#include <span>

namespace dfgap {

inline uint32_t crc32_of(std::span<const std::byte> bytes) {
  return static_cast<uint32_t>(
      ::crc32_z(0L, reinterpret_cast<const Bytef*>(bytes.data()), static_cast<z_size_t>(bytes.size())));
}

inline uint32_t crc32_of(std::span<const uint8_t> bytes) { return crc32_of(std::as_bytes(bytes)); }

}  // namespace dfgap
