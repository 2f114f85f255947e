#pragma once
// The status page as `run` and `replay` start it: what it shows taken from the configuration and
// the PLC interface, the server bound, its address logged.
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "app/edge/config.h"
#include "app/edge/plc_interface.h"
#include "app/edge/recent_log.h"
#include "app/edge/status_feed.h"
#include "app/edge/status_server.h"
#include "common/result.h"

namespace dfgap::edge {

struct StatusPageContext {
  std::string mode;    // "run" / "replay"
  std::string camera;  // the camera's or the inputs' description
  std::optional<std::array<double, 4>> intrinsics;
  std::function<uint64_t()> keepalives;  // empty: no watchdog
};

// Error: the address cannot be bound, or the JPEG encoder failed (StatusServer::start).
Result<std::unique_ptr<StatusServer>> start_status_page(const EdgeConfig& config, const PlcInterface& plc,
                                                        StatusFeed& feed, const RecentLog* log,
                                                        StatusPageContext context);

}  // namespace dfgap::edge
