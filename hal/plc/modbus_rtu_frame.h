#pragma once
// Modbus RTU framing for a server, without the I/O: from the first bytes of a frame as they
// arrive, whether it is for this slave, how long it is (by its function code) and, once whole,
// whether its CRC holds. The RTU server's reader (modbus_rtu_server.cc) reads what this asks for
// and skips to the next silence on anything else; the fuzzer drives it from bytes.
#include <cstdint>
#include <span>

namespace dfgap::plc {

uint16_t modbus_crc16(std::span<const uint8_t> bytes);  // the CRC an RTU frame ends with (low byte first)

struct RtuFrameCheck {
  enum Kind {
    kNeedMore,  // read until the frame holds `length` bytes, then ask again
    kFrame,     // the first `length` bytes are a whole request for this slave (or a broadcast)
    kNotForUs,  // another slave's traffic
    kBad,       // an unknown function, a length past the RTU ADU, or a CRC that does not hold
  };
  Kind kind;
  int length;
};

// have: the frame's bytes read so far (the reader never reads past the length asked for).
RtuFrameCheck rtu_frame_check(std::span<const uint8_t> have, int slave_id);

}  // namespace dfgap::plc
