#include "hal/plc/modbus_tcp_frame.h"

#include "hal/plc/modbus_request_shape.h"

namespace dfgap::plc {

int mbap_pdu_length(std::span<const uint8_t, kMbapHeaderBytes> header) {
  const int protocol = (header[2] << 8) | header[3];
  const int length = (header[4] << 8) | header[5];
  if (protocol != 0 || length < 2 || length > 254) return -1;
  return length - 1;  // the unit id is counted in the length but sits in the header
}

bool pdu_complete(std::span<const uint8_t> pdu) {
  if (pdu.empty()) return false;
  // 128..255 are the exception replies' codes, never a request's: no exception reply can name
  // them (libmodbus's function + 0x80 wraps to a normal function code), and RTU drops them too.
  if (pdu[0] & 0x80) return false;
  const RequestShape shape = request_shape(pdu[0]);
  if (shape.fixed < 0) return true;
  const size_t head = 1 + static_cast<size_t>(shape.fixed);
  if (pdu.size() < head) return false;
  const size_t counted = shape.count_at >= 0 ? pdu[1 + static_cast<size_t>(shape.count_at)] : 0;
  return pdu.size() >= head + counted;
}

}  // namespace dfgap::plc
