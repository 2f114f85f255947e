#pragma once
// Modbus TCP server on the register image (libmodbus 3.1.6 builds the replies). An acceptor thread
// admits clients (allow-list) and gives each connection its own thread, so a client that stalls
// mid-request or stops reading holds up nobody else: its thread drops it at the request deadline
// (or the send timeout). When every slot is taken, a new client takes the longest-idle one's: a
// PLC that power-cycled leaves half-open connections behind, and they must not lock it out.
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
  int max_connections = 256;              // 1..500 (a thread each); one more drops the longest-idle
  std::vector<std::string> allow;         // clients admitted ("a.b.c.d", "a.b.c.d/n"); empty: any
  bool allow_writes = true;               // control-block writes at all
  std::vector<std::string> write_allow;   // clients that may write; empty: none ("0.0.0.0/0": all)
  int request_timeout_ms = 1000;          // a whole request, from its first byte
  int send_timeout_ms = 2000;             // a client that stops reading is dropped after this
  int idle_timeout_s = 60;                // drop connections silent this long; 0: never
};

struct TcpServerStats {
  uint64_t accepted = 0;
  uint64_t refused_address = 0;  // not on the allow-list
  uint64_t refused_limit = 0;    // no thread could be started for it
  uint64_t evicted = 0;          // the longest-idle connection, dropped for a new client
  uint64_t active = 0;
  uint64_t requests = 0;
  uint64_t exceptions = 0;
  uint64_t dropped_idle = 0;     // silent for idle_timeout_s
  uint64_t dropped_timeout = 0;  // a request not whole by the request deadline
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
    bool evicted = false;                  // acceptor thread only
    std::atomic<int64_t> last_active_ns{0};  // steady clock: accepted, or a request's first byte
  };
  ModbusTcpServer(const TcpServerConfig& config, PlcHandshake& plc, AddressFilter allow,
                  AddressFilter write_allow, UniqueFd listen_fd, UniqueFd stop_fd, uint16_t port);
  void accept_loop();
  // Takes one client off the listen queue; false when none is waiting.
  bool admit_next();
  void serve(Connection& c);
  void reap(bool all);
  // Makes room for one more connection: drops the longest-idle one when every slot is taken.
  void evict_if_full();

  const TcpServerConfig config_;
  PlcHandshake& plc_;
  const AddressFilter allow_, write_allow_;
  const UniqueFd listen_fd_, stop_fd_;
  const uint16_t port_;
  std::list<std::unique_ptr<Connection>> connections_;  // acceptor thread only

  std::atomic<uint64_t> accepted_{0}, refused_address_{0}, refused_limit_{0}, evicted_{0}, active_{0},
      requests_{0}, exceptions_{0}, dropped_idle_{0}, dropped_timeout_{0}, dropped_malformed_{0},
      dropped_not_reading_{0};
  std::thread acceptor_;
};

}  // namespace dfgap::plc
