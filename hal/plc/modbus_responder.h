#pragma once
// Answers one Modbus request (as libmodbus's modbus_receive returns it, TCP or RTU) from the
// register image: read holding / input registers (3, 4), write single / multiple registers (6, 16);
// any other function gets exception 1 (ILLEGAL FUNCTION), as do writes where they are not
// allowed; addresses outside the image (or, for writes, the control block) get 2 (ILLEGAL DATA
// ADDRESS); bad quantities, byte counts and reserved bits get 3 (ILLEGAL DATA VALUE), as does a
// write single register with bytes after its value (not applied).
// One responder per connection thread: it owns the reply buffer libmodbus builds answers from.
#include <atomic>
#include <cstdint>
#include <vector>

#include <modbus/modbus.h>

#include "hal/plc/plc_handshake.h"

namespace dfgap::plc {

struct ResponderCounters {
  uint64_t requests = 0;
  uint64_t exceptions = 0;
};

class ModbusResponder {
 public:
  // exceptions_total: a server's counter, raised before an exception reply goes out, so that a
  // client reading the metrics after its answer sees its own exception counted. May be null.
  ModbusResponder(PlcHandshake& plc, bool allow_writes, std::atomic<uint64_t>* exceptions_total = nullptr);
  // request/length: what modbus_receive returned. Returns the exception code sent (0: a normal
  // reply) or -1 when sending failed (the peer is gone).
  int answer(modbus_t* ctx, const uint8_t* request, int length);
  const ResponderCounters& counters() const { return counters_; }

 private:
  int exception(modbus_t* ctx, const uint8_t* request, int code);

  PlcHandshake& plc_;
  const bool allow_writes_;
  std::atomic<uint64_t>* const exceptions_total_;
  std::vector<uint16_t> words_;  // the image's address space; libmodbus replies from it
  modbus_mapping_t mapping_{};
  ResponderCounters counters_;
};

}  // namespace dfgap::plc
