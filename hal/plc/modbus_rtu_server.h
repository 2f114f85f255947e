#pragma once
// Modbus RTU server (libmodbus 3.1.6) on a serial device, on its own thread: one slave id,
// baud / parity / data and stop bits, optional kernel RS-485 mode (TIOCSRS485, where the driver
// has it) and libmodbus's software RTS direction control. Frames for other slaves are ignored;
// broadcasts (slave 0) are applied but never answered; a frame with a bad CRC is dropped up to
// the next silence. Frames are read here rather than by modbus_receive (see FrameReader in the
// .cc); libmodbus opens and configures the port and sends the replies. A device that goes away
// is reopened with back-off.
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>

#include "common/config_check.h"
#include "common/result.h"
#include "common/unique_fd.h"
#include "hal/plc/plc_handshake.h"

namespace dfgap::plc {

struct RtuServerConfig {
  std::string device;          // e.g. /dev/ttyS1, /dev/ttyUSB0
  int baud = 19200;
  char parity = 'E';           // 'N', 'E' or 'O' (Modbus's default is even)
  int data_bits = 8;
  int stop_bits = 1;           // 1 or 2
  int slave_id = 1;            // 1..247
  bool rs485 = false;          // kernel RS-485 mode; an error where the driver lacks it
  std::string rts = "none";    // software RTS around sends: none, up (RTS on while sending), down
  int rts_delay_us = -1;       // libmodbus's RTS delay; -1: its default (one character)
  bool allow_writes = true;
  int byte_timeout_ms = 50;    // the longest pause inside one request (USB adapters batch bytes)
};

struct RtuServerStats {
  uint64_t requests = 0;       // answered (or applied, for broadcasts)
  uint64_t exceptions = 0;
  uint64_t bad_frames = 0;     // CRC errors, frames cut short
  uint64_t reopens = 0;
};

class ModbusRtuServer {
 public:
  // Every problem with config, keyed as [modbus.rtu] names the field (device, parity, ...).
  static void check(const RtuServerConfig& config, const ConfigProblems& fail);
  // Error: the first problem check() finds, or the device cannot be opened and set up.
  static Result<std::unique_ptr<ModbusRtuServer>> start(const RtuServerConfig& config, PlcHandshake& plc);
  ~ModbusRtuServer();
  ModbusRtuServer(const ModbusRtuServer&) = delete;
  ModbusRtuServer& operator=(const ModbusRtuServer&) = delete;
  RtuServerStats stats() const;

 private:
  using Context = std::unique_ptr<void, void (*)(void*)>;  // a modbus_t*, closed and freed
  ModbusRtuServer(const RtuServerConfig& config, PlcHandshake& plc, Context ctx, UniqueFd stop_fd);
  void serve();

  const RtuServerConfig config_;
  PlcHandshake& plc_;
  Context ctx_;
  const UniqueFd stop_fd_;
  std::atomic<uint64_t> requests_{0}, exceptions_{0}, bad_frames_{0}, reopens_{0};
  std::thread thread_;
};

}  // namespace dfgap::plc
