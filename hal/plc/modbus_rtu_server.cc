#include "hal/plc/modbus_rtu_server.h"

#include <poll.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include <modbus/modbus.h>

#include "hal/plc/modbus_responder.h"
#include "hal/plc/modbus_rtu_frame.h"

namespace dfgap::plc {
namespace {

modbus_t* as_ctx(void* p) { return static_cast<modbus_t*>(p); }

// libmodbus's RTU close skips a device that is not open, so this is safe after a failed connect.
void close_and_free(void* p) {
  modbus_close(as_ctx(p));
  modbus_free(as_ctx(p));
}

// Frame reading for a server on a multi-drop line. libmodbus 3.1.6's modbus_receive, after a
// request for another slave, takes the next frame to be that slave's reply and discards it: where
// that slave is absent or slow, the next request for us is lost and the line falls out of step.
// Here a frame for us is read by its function code (byte timeout between bytes), and anything
// else (another slave's traffic, a bad CRC, an unknown function) is skipped up to the next
// silence of 3.5 characters, which is how Modbus RTU delimits frames. What to read next, and
// whether a frame is whole and ours, is rtu_frame_check's (modbus_rtu_frame.h).
class FrameReader {
 public:
  FrameReader(const RtuServerConfig& c, int stop_fd) : c_(c), stop_fd_(stop_fd) {
    const int bits = 1 + c.data_bits + (c.parity == 'N' ? 0 : 1) + c.stop_bits;
    gap_us_ = c.baud > 19200 ? 1750 : static_cast<int>(3.5 * bits * 1e6 / c.baud);
  }
  enum Outcome { kFrame, kSkipped, kBad, kStop, kDeviceError };

  Outcome read(int fd, uint8_t* buf, int& length) {
    length = 0;
    pollfd p[2] = {{fd, POLLIN, 0}, {stop_fd_, POLLIN, 0}};
    if (poll(p, 2, -1) < 0) return errno == EINTR ? kSkipped : kDeviceError;
    if (p[1].revents) return kStop;
    if (p[0].revents & (POLLERR | POLLNVAL | POLLHUP)) return kDeviceError;
    for (;;) {
      const RtuFrameCheck check = rtu_frame_check({buf, static_cast<size_t>(length)}, c_.slave_id);
      switch (check.kind) {
        case RtuFrameCheck::kFrame: return kFrame;
        case RtuFrameCheck::kNotForUs: return skip(fd, kSkipped);
        case RtuFrameCheck::kBad: return skip(fd, kBad);
        case RtuFrameCheck::kNeedMore:
          if (!get(fd, buf, length, check.length, c_.byte_timeout_ms)) return skip(fd, kBad);
          break;
      }
    }
  }

 private:
  // Reads until buf holds `want` bytes, waiting at most timeout_ms for each chunk.
  bool get(int fd, uint8_t* buf, int& have, int want, int timeout_ms) {
    while (have < want) {
      pollfd p{fd, POLLIN, 0};
      if (poll(&p, 1, timeout_ms) <= 0) return false;
      const ssize_t n = ::read(fd, buf + have, static_cast<size_t>(want - have));
      if (n <= 0) return false;
      have += static_cast<int>(n);
    }
    return true;
  }
  // Drops bytes until the line has been silent for one frame gap. A noisy line may never fall
  // silent, so the stop event is watched here too.
  Outcome skip(int fd, Outcome outcome) {
    uint8_t junk[256];
    for (;;) {
      pollfd p[2] = {{fd, POLLIN, 0}, {stop_fd_, POLLIN, 0}};
      const int r = poll(p, 2, std::max(1, (gap_us_ + 999) / 1000));
      if (r > 0 && p[1].revents) return kStop;
      if (r <= 0 || (p[0].revents & (POLLERR | POLLHUP | POLLNVAL))) return outcome;
      if (::read(fd, junk, sizeof junk) <= 0) return outcome;
    }
  }

  const RtuServerConfig& c_;
  const int stop_fd_;
  int gap_us_;
};

Status configure(modbus_t* ctx, const RtuServerConfig& c) {
  if (modbus_set_slave(ctx, c.slave_id) < 0) return Error{"slave id: " + std::string(modbus_strerror(errno))};
  const auto ms = static_cast<uint32_t>(c.byte_timeout_ms);  // libmodbus wants microseconds < 10^6
  modbus_set_byte_timeout(ctx, ms / 1000, (ms % 1000) * 1000);
  modbus_set_error_recovery(ctx, MODBUS_ERROR_RECOVERY_NONE);
  if (modbus_connect(ctx) < 0) return Error{c.device + ": cannot open: " + modbus_strerror(errno)};
  if (c.rs485 && modbus_rtu_set_serial_mode(ctx, MODBUS_RTU_RS485) < 0) {
    const std::string why = modbus_strerror(errno);
    modbus_close(ctx);
    return Error{c.device + ": the driver has no RS-485 mode (TIOCSRS485: " + why +
                 "); use an adapter that switches direction itself and rs485 off, or rts up/down"};
  }
  if (c.rts != "none") {
    const int mode = c.rts == "up" ? MODBUS_RTU_RTS_UP : MODBUS_RTU_RTS_DOWN;
    if (modbus_rtu_set_rts(ctx, mode) < 0 ||
        (c.rts_delay_us >= 0 && modbus_rtu_set_rts_delay(ctx, c.rts_delay_us) < 0)) {
      const std::string why = modbus_strerror(errno);
      modbus_close(ctx);
      return Error{c.device + ": RTS control: " + why};
    }
  }
  return Status::Ok();
}

}  // namespace

void ModbusRtuServer::check(const RtuServerConfig& config, const ConfigProblems& fail) {
  if (config.device.empty()) fail("device", "no serial device given");
  if (config.baud < 1) fail("baud", std::to_string(config.baud) + ": must be > 0");
  if (config.parity != 'N' && config.parity != 'E' && config.parity != 'O')
    fail("parity", std::string(1, '\'') + config.parity + "': expected N, E or O");
  // Fewer than 7 data bits cannot carry a Modbus byte at all; 7 stays for gateways set up that way.
  if (config.data_bits != 7 && config.data_bits != 8) fail("data_bits", std::to_string(config.data_bits) + ": 7 or 8");
  if (config.stop_bits != 1 && config.stop_bits != 2) fail("stop_bits", std::to_string(config.stop_bits) + ": 1 or 2");
  if (config.slave_id < 1 || config.slave_id > 247) fail("slave_id", std::to_string(config.slave_id) + ": 1..247");
  if (config.rts != "none" && config.rts != "up" && config.rts != "down")
    fail("rts", "'" + config.rts + "': expected none, up or down");
  if (config.byte_timeout_ms < 1) fail("byte_timeout_ms", "must be > 0");
}

Result<std::unique_ptr<ModbusRtuServer>> ModbusRtuServer::start(const RtuServerConfig& config,
                                                                 PlcHandshake& plc) {
  if (Status s = first_config_problem("rtu ", [&](const ConfigProblems& fail) { check(config, fail); }); !s)
    return s.error();
  modbus_t* ctx = modbus_new_rtu(config.device.c_str(), config.baud, config.parity, config.data_bits,
                                 config.stop_bits);
  if (!ctx) return Error{config.device + ": " + modbus_strerror(errno) + " (baud " + std::to_string(config.baud) + ")"};
  ModbusRtuServer::Context owned(ctx, &close_and_free);
  if (Status s = configure(ctx, config); !s) return s.error();
  UniqueFd stop(eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK));
  if (!stop) return Error{std::string("eventfd: ") + std::strerror(errno)};
  return std::unique_ptr<ModbusRtuServer>(new ModbusRtuServer(config, plc, std::move(owned), std::move(stop)));
}

ModbusRtuServer::ModbusRtuServer(const RtuServerConfig& config, PlcHandshake& plc, Context ctx, UniqueFd stop_fd)
    : config_(config), plc_(plc), ctx_(std::move(ctx)), stop_fd_(std::move(stop_fd)) {
  thread_ = std::thread([this] { serve(); });
}

ModbusRtuServer::~ModbusRtuServer() {
  const uint64_t one = 1;
  [[maybe_unused]] ssize_t n = write(stop_fd_.get(), &one, sizeof one);
  thread_.join();
}

RtuServerStats ModbusRtuServer::stats() const { return {requests_, exceptions_, bad_frames_, reopens_}; }

void ModbusRtuServer::serve() {
  modbus_t* ctx = as_ctx(ctx_.get());
  ModbusResponder responder(plc_, config_.allow_writes, &exceptions_);
  FrameReader reader(config_, stop_fd_.get());
  uint8_t request[MODBUS_RTU_MAX_ADU_LENGTH];
  int backoff_ms = 100;
  bool open = true;
  for (;;) {
    if (!open) {  // the device went away: reopen with back-off, stop still heard
      pollfd s{stop_fd_.get(), POLLIN, 0};
      if (poll(&s, 1, backoff_ms) > 0) return;
      backoff_ms = std::min(backoff_ms * 2, 5000);
      if (!configure(ctx, config_)) continue;
      ++reopens_;
      open = true;
      backoff_ms = 100;
    }
    int length = 0;
    switch (reader.read(modbus_get_socket(ctx), request, length)) {
      case FrameReader::kStop: return;
      case FrameReader::kSkipped: continue;  // another slave's traffic
      case FrameReader::kBad: ++bad_frames_; continue;
      case FrameReader::kDeviceError:  // EIO, hang-up: the device is gone
        modbus_close(ctx);
        open = false;
        continue;
      case FrameReader::kFrame: break;
    }
    ++requests_;  // before the reply (an exception too, by the responder), as the TCP server
    responder.answer(ctx, request, length);
  }
}

}  // namespace dfgap::plc
