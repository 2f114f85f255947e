#pragma once
// Everything the status page and /metrics show, gathered at one moment by the page's threads
// (status_server.cc), and its JSON form for the page's script (/status.json).
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/edge/frame_result.h"
#include "app/edge/recent_log.h"
#include "app/edge/stage_histograms.h"
#include "app/edge/status_feed.h"
#include "hal/plc/modbus_rtu_server.h"
#include "hal/plc/modbus_tcp_server.h"

namespace dfgap::edge {

enum class CameraState { kWaiting, kStreaming, kLost, kEnded };
std::string_view camera_state_name(CameraState s);  // "waiting", "streaming", "lost", "ended"
inline constexpr std::array<CameraState, 4> kCameraStates{CameraState::kWaiting, CameraState::kStreaming,
                                                          CameraState::kLost, CameraState::kEnded};
std::string_view plc_error_name(uint16_t code);     // "none", "camera lost", ...

// The frame the page shows, without its pixels (those are the JPEG).
struct ShownFrame {
  uint64_t id = 0;                 // StatusFrame::ordinal; 0: none yet
  uint64_t sequence = 0;
  int width = 0, height = 0;
  uint32_t trigger_id = 0;
  int64_t t_capture_unix_ms = 0;
  double latency_ms = 0;
  StageTimes times;
  int count = 0;
  std::array<PartResult, plc::kMaxPartsCap> parts{};
  std::array<plc::PartRecord, plc::kMaxPartsCap> records{};  // grasp targets as the PLC has them
};

struct StatusReport {
  std::string mode;                // "run", "replay"
  std::string camera, model;       // descriptions
  double uptime_s = 0;
  CameraState camera_state = CameraState::kWaiting;
  uint16_t plc_status = 0, plc_error = 0;
  StatusCounters counters;
  std::array<HistogramCounts, kTimedStages> histograms{};
  double frames_per_second = 0;    // published, over the last 10 s
  bool watchdog = false;           // keep-alives are sent (a service manager asked for them)
  uint64_t keepalives = 0;
  bool tcp = false, rtu = false;   // which Modbus servers run
  int tcp_port = 0;
  std::string rtu_device;
  plc::TcpServerStats tcp_stats;
  plc::RtuServerStats rtu_stats;
  std::vector<LogLine> log;        // the newest warnings and errors, oldest first
  uint64_t log_total = 0;
  ShownFrame frame;
};

nlohmann::json status_json(const StatusReport& r);

}  // namespace dfgap::edge
