#pragma once
// How long a Modbus request is, from its function code: the RTU reader and the TCP framing both
// need it to tell a complete request from a short one.
#include <cstdint>

namespace dfgap::plc {

// Bytes of a request after the function code up to (not including) a byte count that follows,
// and where that count sits; fixed -1: the length is not known from the function code.
struct RequestShape {
  int fixed;
  int count_at;  // index after the function code of a byte count adding to the length; -1: none
};

constexpr RequestShape request_shape(uint8_t function) {
  switch (function) {
    case 1: case 2: case 3: case 4: case 5: case 6: case 8: return {4, -1};
    case 7: case 11: case 12: case 17: return {0, -1};
    case 15: case 16: return {5, 4};
    case 20: case 21: return {1, 0};
    case 22: return {6, -1};
    case 23: return {9, 8};
    case 24: return {2, -1};
    default: return {-1, -1};
  }
}

}  // namespace dfgap::plc
