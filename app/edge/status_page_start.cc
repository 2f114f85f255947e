#include "app/edge/status_page_start.h"

#include <utility>

#include <spdlog/spdlog.h>

namespace dfgap::edge {

Result<std::unique_ptr<StatusServer>> start_status_page(const EdgeConfig& config, const PlcInterface& plc,
                                                        StatusFeed& feed, const RecentLog* log,
                                                        StatusPageContext context) {
  StatusSources sources;
  sources.feed = &feed;
  sources.plc = plc.handshake.get();
  sources.tcp = plc.tcp.get();
  sources.rtu = plc.rtu.get();
  sources.rtu_device = config.modbus.rtu.device;
  sources.keepalives = std::move(context.keepalives);
  sources.log = log;
  sources.mode = std::move(context.mode);
  sources.camera = std::move(context.camera);
  sources.model = config.model.path.string();
  sources.intrinsics = context.intrinsics;
  auto started = StatusServer::start(config.status_page, std::move(sources));
  if (started) spdlog::info("status page: {} (read-only; /metrics for Prometheus)", (*started)->url());
  return started;
}

}  // namespace dfgap::edge
