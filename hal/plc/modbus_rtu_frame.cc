#include "hal/plc/modbus_rtu_frame.h"

#include <modbus/modbus.h>

#include "hal/plc/modbus_request_shape.h"

namespace dfgap::plc {

uint16_t modbus_crc16(std::span<const uint8_t> bytes) {
  uint16_t crc = 0xFFFF;
  for (const uint8_t byte : bytes) {
    crc ^= byte;
    for (int b = 0; b < 8; ++b) crc = (crc & 1) ? static_cast<uint16_t>((crc >> 1) ^ 0xA001) : crc >> 1;
  }
  return crc;
}

RtuFrameCheck rtu_frame_check(std::span<const uint8_t> have, int slave_id) {
  const auto n = static_cast<int>(have.size());
  if (n < 2) return {RtuFrameCheck::kNeedMore, 2};  // slave id and function code
  if (have[0] != slave_id && have[0] != MODBUS_BROADCAST_ADDRESS) return {RtuFrameCheck::kNotForUs, 0};
  const RequestShape shape = request_shape(have[1]);
  if (shape.fixed < 0) return {RtuFrameCheck::kBad, 0};
  if (n < 2 + shape.fixed) return {RtuFrameCheck::kNeedMore, 2 + shape.fixed};
  int total = 2 + shape.fixed + 2;
  if (shape.count_at >= 0) total += have[2 + static_cast<size_t>(shape.count_at)];
  if (total > MODBUS_RTU_MAX_ADU_LENGTH) return {RtuFrameCheck::kBad, 0};
  if (n < total) return {RtuFrameCheck::kNeedMore, total};
  const uint16_t crc = modbus_crc16(have.first(static_cast<size_t>(total - 2)));
  if (have[static_cast<size_t>(total - 2)] != (crc & 0xFF) || have[static_cast<size_t>(total - 1)] != (crc >> 8))
    return {RtuFrameCheck::kBad, 0};
  return {RtuFrameCheck::kFrame, total};
}

}  // namespace dfgap::plc
