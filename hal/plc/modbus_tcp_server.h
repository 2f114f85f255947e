#pragma once
// Modbus TCP server on the register image (libmodbus 3.1.6). An acceptor thread admits clients
// (allow-list, connection limit) and gives each connection its own thread and libmodbus context,
// so a client that stalls mid-frame or stops reading holds up nobody else: its thread waits out
// the byte timeout (or the send timeout) and drops it.
#include <atomic>
#include <cstdint>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "common/config_check.h"
#include "common/result.h"
#include "common/unique_fd.h"
#include "hal/plc/address_filter.h"
#include "hal/plc/plc_handshake.h"

namespace dfgap::plc {

struct TcpServerConfig {
  std::string bind_address = "0.0.0.0";   // IPv4
  uint16_t port = 502;                    // 0: any free port (port() says which)
  int max_connections = 16;               // 1..500 (libmodbus waits with select(): fds < 1024)
  std::vector<std::string> allow;         // clients admitted ("a.b.c.d", "a.b.c.d/n"); empty: any
  bool allow_writes = true;               // control-block writes at all
  std::vector<std::string> write_allow;   // clients that may write; empty: every admitted client
  int byte_timeout_ms = 500;              // the longest pause inside one request
  int send_timeout_ms = 2000;             // a client that stops reading is dropped after this
  int idle_timeout_s = 0;                 // drop connections silent this long; 0: never
};

struct TcpServerStats {
  uint64_t accepted = 0;
  uint64_t refused_address = 0;  // not on the allow-list
  uint64_t refused_limit = 0;    // max_connections reached
  uint64_t active = 0;
  uint64_t requests = 0;
  uint64_t exceptions = 0;
  uint64_t dropped_timeout = 0;  // half a frame, then silence past the byte timeout
  uint64_t dropped_malformed = 0;
  uint64_t dropped_not_reading = 0;  // a reply could not be sent within the send timeout
};

class ModbusTcpServer {
 public:
  // Every problem with config, keyed as [modbus] names the field (bind, allow, max_connections, ...).
  static void check(const TcpServerConfig& config, const ConfigProblems& fail);
  // Error: the first problem check() finds, or the socket cannot be bound.
  static Result<std::unique_ptr<ModbusTcpServer>> start(const TcpServerConfig& config, PlcHandshake& plc);
  ~ModbusTcpServer();  // stops accepting, closes every connection, joins every thread
  ModbusTcpServer(const ModbusTcpServer&) = delete;
  ModbusTcpServer& operator=(const ModbusTcpServer&) = delete;

  uint16_t port() const { return port_; }
  TcpServerStats stats() const;

 private:
  struct Connection {
    UniqueFd fd;
    bool may_write = false;
    std::thread thread;
    std::atomic<bool> done{false};
  };
  ModbusTcpServer(const TcpServerConfig& config, PlcHandshake& plc, AddressFilter allow,
                  AddressFilter write_allow, UniqueFd listen_fd, UniqueFd stop_fd, uint16_t port);
  void accept_loop();
  void serve(Connection& c);
  void reap(bool all);

  const TcpServerConfig config_;
  PlcHandshake& plc_;
  const AddressFilter allow_, write_allow_;
  const UniqueFd listen_fd_, stop_fd_;
  const uint16_t port_;
  std::list<std::unique_ptr<Connection>> connections_;  // acceptor thread only

  std::atomic<uint64_t> accepted_{0}, refused_address_{0}, refused_limit_{0}, active_{0},
      requests_{0}, exceptions_{0}, dropped_timeout_{0}, dropped_malformed_{0},
      dropped_not_reading_{0};
  std::thread acceptor_;
};

}  // namespace dfgap::plc
