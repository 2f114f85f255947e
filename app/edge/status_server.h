#pragma once
// The read-only status page and /metrics over HTTP (cpp-httplib, the only user of it): GET /
// (the page, status_page_html.h), /status.json (status_report.h), /frame.jpg (the newest frame
// drawn, status_render.h) and /metrics (prometheus_text.h); every other method is refused with
// 405. Its own threads do all the work: a renderer that takes the newest frame from the feed
// (status_feed.h) and draws it, the listener and a few request workers. The loop never waits
// for them.
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "app/edge/config.h"
#include "app/edge/recent_log.h"
#include "app/edge/status_feed.h"
#include "common/result.h"
#include "hal/plc/modbus_rtu_server.h"
#include "hal/plc/modbus_tcp_server.h"
#include "hal/plc/plc_handshake.h"

namespace dfgap::edge {

struct StatusSources {
  StatusFeed* feed = nullptr;                         // required
  const plc::PlcHandshake* plc = nullptr;             // status and error code; may be null
  const plc::ModbusTcpServer* tcp = nullptr;          // may be null (not serving TCP)
  const plc::ModbusRtuServer* rtu = nullptr;
  std::string rtu_device;
  std::function<uint64_t()> keepalives;               // watchdog keep-alives; empty: no watchdog
  const RecentLog* log = nullptr;                     // may be null
  std::string mode, camera, model;                    // "run" / "replay", descriptions
  std::optional<std::array<double, 4>> intrinsics;    // for the part axes
};

class StatusServer {
 public:
  // thread_init runs first on each of the server's threads (tests tell their heap calls apart
  // from the loop's with it). Error: the address cannot be bound, or the JPEG encoder failed.
  static Result<std::unique_ptr<StatusServer>> start(const StatusPageConfig& config, StatusSources sources,
                                                     std::function<void()> thread_init = {});
  ~StatusServer();  // stops listening, finishes the requests in flight, joins every thread
  StatusServer(const StatusServer&) = delete;
  StatusServer& operator=(const StatusServer&) = delete;

  uint16_t port() const;
  std::string url() const;  // http://BIND:PORT/

 private:
  struct Impl;
  explicit StatusServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace dfgap::edge
