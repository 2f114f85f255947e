#include "hal/plc/modbus_responder.h"

#include <span>

namespace dfgap::plc {
namespace {

uint16_t word_at(const uint8_t* p) { return static_cast<uint16_t>((p[0] << 8) | p[1]); }

}  // namespace

ModbusResponder::ModbusResponder(PlcHandshake& plc, bool allow_writes, std::atomic<uint64_t>* exceptions_total)
    : plc_(plc), allow_writes_(allow_writes), exceptions_total_(exceptions_total), words_(plc.size()) {
  // Holding and input registers are one address space; no coils or discrete inputs.
  mapping_.nb_registers = mapping_.nb_input_registers = static_cast<int>(words_.size());
  mapping_.tab_registers = mapping_.tab_input_registers = words_.data();
}

int ModbusResponder::exception(modbus_t* ctx, const uint8_t* request, int code) {
  ++counters_.exceptions;
  if (exceptions_total_) exceptions_total_->fetch_add(1, std::memory_order_relaxed);
  // RTU broadcasts (slave 0) are never answered, not even with an exception.
  if (modbus_get_header_length(ctx) == 1 && request[0] == MODBUS_BROADCAST_ADDRESS) return code;
  return modbus_reply_exception(ctx, request, static_cast<unsigned>(code)) < 0 ? -1 : code;
}

int ModbusResponder::answer(modbus_t* ctx, const uint8_t* request, int length) {
  ++counters_.requests;
  const int o = modbus_get_header_length(ctx);
  // modbus_receive has read the function code and, for the functions below, their whole body.
  if (length < o + 1) return exception(ctx, request, MODBUS_EXCEPTION_ILLEGAL_FUNCTION);
  const uint8_t function = request[o];
  const uint8_t* body = request + o + 1;
  // An RTU request ends in its CRC (the header is the slave id alone); a TCP one has none.
  const int checksum = o == 1 ? 2 : 0;
  const int body_length = length - o - 1 - checksum;
  switch (function) {
    case MODBUS_FC_READ_HOLDING_REGISTERS:
    case MODBUS_FC_READ_INPUT_REGISTERS: {
      if (body_length < 4) return exception(ctx, request, MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE);
      const uint16_t address = word_at(body), count = word_at(body + 2);
      if (count < 1 || count > MODBUS_MAX_READ_REGISTERS)
        return exception(ctx, request, MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE);
      // Checked before the destination is formed: a pointer past the image is undefined even unused.
      if (size_t(address) + count > words_.size())
        return exception(ctx, request, MODBUS_EXCEPTION_ILLEGAL_DATA_ADDRESS);
      const std::span<uint16_t> out = std::span<uint16_t>(words_).subspan(address, count);
      if (const uint8_t e = plc_.read(address, count, out.data())) return exception(ctx, request, e);
      break;
    }
    case MODBUS_FC_WRITE_SINGLE_REGISTER: {
      if (!allow_writes_) return exception(ctx, request, MODBUS_EXCEPTION_ILLEGAL_FUNCTION);
      // Exactly its address and value: the reply is the request echoed, and Debian 12's libmodbus
      // (3.1.6-2.1+deb12u1) sends exception 3 itself for a longer one; the write would already
      // have been applied under a reply that says it was refused.
      if (body_length != 4) return exception(ctx, request, MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE);
      const uint16_t address = word_at(body), value = word_at(body + 2);
      if (const uint8_t e = plc_.write(address, 1, &value)) return exception(ctx, request, e);
      break;
    }
    case MODBUS_FC_WRITE_MULTIPLE_REGISTERS: {
      if (!allow_writes_) return exception(ctx, request, MODBUS_EXCEPTION_ILLEGAL_FUNCTION);
      if (body_length < 5) return exception(ctx, request, MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE);
      const uint16_t address = word_at(body), count = word_at(body + 2);
      const int bytes = body[4];
      if (count < 1 || count > MODBUS_MAX_WRITE_REGISTERS || bytes != 2 * count || body_length < 5 + bytes)
        return exception(ctx, request, MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE);
      uint16_t values[MODBUS_MAX_WRITE_REGISTERS];
      for (int k = 0; k < count; ++k) values[k] = word_at(body + 5 + 2 * k);
      if (size_t(address) + count > words_.size())
        return exception(ctx, request, MODBUS_EXCEPTION_ILLEGAL_DATA_ADDRESS);
      if (const uint8_t e = plc_.write(address, count, values)) return exception(ctx, request, e);
      break;
    }
    default:
      return exception(ctx, request, MODBUS_EXCEPTION_ILLEGAL_FUNCTION);
  }
  // The request is valid against the mapping: libmodbus builds the normal reply (for writes, the
  // echo; the value it stores in words_ is never read back).
  return modbus_reply(ctx, request, length, &mapping_) < 0 ? -1 : 0;
}

}  // namespace dfgap::plc
