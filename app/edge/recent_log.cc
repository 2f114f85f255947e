#include "app/edge/recent_log.h"

#include <algorithm>
#include <chrono>

#include <spdlog/spdlog.h>

namespace dfgap::edge {

void RecentLog::sink_it_(const spdlog::details::log_msg& msg) {
  if (msg.level < spdlog::level::warn) return;
  const std::lock_guard lock(mutex_);
  Entry& e = ring_[written_ % kLines];
  e.unix_ms = std::chrono::duration_cast<std::chrono::milliseconds>(msg.time.time_since_epoch()).count();
  e.level = msg.level;
  e.length = std::min(msg.payload.size(), kChars);
  std::copy_n(msg.payload.data(), e.length, e.text.begin());
  ++written_;
}

std::vector<LogLine> RecentLog::lines() const {
  const std::lock_guard lock(mutex_);
  std::vector<LogLine> out;
  const uint64_t first = written_ > kLines ? written_ - kLines : 0;
  for (uint64_t i = first; i < written_; ++i) {
    const Entry& e = ring_[i % kLines];
    out.push_back(LogLine{e.unix_ms,
                          e.level == spdlog::level::warn ? "warning" : e.level == spdlog::level::err ? "error" : "critical",
                          std::string(e.text.data(), e.length)});
  }
  return out;
}

uint64_t RecentLog::total() const {
  const std::lock_guard lock(mutex_);
  return written_;
}

std::shared_ptr<RecentLog> attach_recent_log() {
  auto sink = std::make_shared<RecentLog>();
  spdlog::default_logger()->sinks().push_back(sink);
  return sink;
}

}  // namespace dfgap::edge
