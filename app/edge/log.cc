#include "app/edge/log.h"

#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include "app/edge/clock.h"

namespace dfgap::edge {

Status setup_logging(const std::string& level) {
  const spdlog::level::level_enum l = spdlog::level::from_str(level);
  if (l == spdlog::level::off && level != "off") return Error{"log level '" + level + "' is not one of trace, debug, info, warn, error, off"};
  auto logger = spdlog::get("dfgap-edge");
  if (!logger) logger = spdlog::stderr_logger_mt("dfgap-edge");
  logger->set_pattern("%Y-%m-%d %H:%M:%S.%e %^%l%$ %v");
  logger->set_level(l);
  logger->flush_on(spdlog::level::info);
  spdlog::set_default_logger(logger);
  return Status::Ok();
}

RepeatLimiter::RepeatLimiter(int interval_s) : interval_ns_(int64_t{interval_s} * 1000000000) {}

bool RepeatLimiter::should_log(Event e, uint64_t& suppressed) {
  Slot& s = slots_[static_cast<size_t>(e)];
  const int64_t now = monotonic_ns();
  int64_t last = s.last_ns.load(std::memory_order_relaxed);
  if (last != INT64_MIN && now - last < interval_ns_) {
    s.held.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  if (!s.last_ns.compare_exchange_strong(last, now)) {
    s.held.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  suppressed = s.held.exchange(0);
  return true;
}

}  // namespace dfgap::edge
