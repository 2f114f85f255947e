#pragma once
// The newest warnings and errors the service logged, kept for the status page: an spdlog sink
// beside stderr's that copies each line's text into a fixed ring, so a loop thread that logs
// allocates nothing more for it. The page reads them from its own threads.
#include <array>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <spdlog/sinks/base_sink.h>

namespace dfgap::edge {

struct LogLine {
  int64_t unix_ms = 0;
  std::string level;  // "warning", "error", "critical"
  std::string text;
};

class RecentLog : public spdlog::sinks::base_sink<spdlog::details::null_mutex> {
 public:
  static constexpr size_t kLines = 16, kChars = 240;  // longer lines are cut

  // Oldest first.
  std::vector<LogLine> lines() const;
  uint64_t total() const;  // warnings and errors since the start

 protected:
  void sink_it_(const spdlog::details::log_msg& msg) override;
  void flush_() override {}

 private:
  struct Entry {
    int64_t unix_ms = 0;
    spdlog::level::level_enum level = spdlog::level::warn;
    size_t length = 0;
    std::array<char, kChars> text{};
  };
  mutable std::mutex mutex_;  // base_sink's is the null one: this guards the ring for readers too
  std::array<Entry, kLines> ring_{};
  uint64_t written_ = 0;
};

// A RecentLog added to the default logger's sinks. Call before any thread logs.
std::shared_ptr<RecentLog> attach_recent_log();

}  // namespace dfgap::edge
