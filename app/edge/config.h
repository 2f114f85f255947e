#pragma once
// dfgap-edge's configuration (app/edge/example.toml documents every field with its default;
// docs/application.md is the reference). Loaded from TOML: an unknown key, a value of the wrong
// type or an impossible value is an error naming the file, line and key, and the service does
// not start.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "app/grasp/grasp_target.h"
#include "common/result.h"
#include "hal/camera/open_source.h"
#include "hal/camera/recorder.h"
#include "hal/gpio/plc_gpio.h"
#include "hal/plc/modbus_rtu_server.h"
#include "hal/plc/modbus_tcp_server.h"
#include "hal/plc/plc_handshake.h"

namespace dfgap::edge {

enum class TriggerMode { kFreeRun, kGpio, kModbus };

struct ModelConfig {
  std::filesystem::path path = "model/weights/dfgap-edge-int8.dfgap";
  int threads = 1;                        // XNNPACK's pool; 0: every step on the reference kernels
  std::optional<double> score_threshold;  // replaces the model's seg.score_threshold
  int max_parts = 16;                     // part masks (and poses) per frame, 1..16
};

struct CameraConfig {
  std::string source = "v4l2:/dev/video0";
  camera::SourceOptions options;          // width, height, format, fps, buffers
  std::vector<double> intrinsics;         // fx, fy, cx, cy in pixels; empty: not calibrated
  int frame_timeout_ms = 1000;            // a grab waits this long before it counts a timeout
};

struct TriggerConfig {
  TriggerMode mode = TriggerMode::kFreeRun;
  int timeout_ms = 2000;                  // an accepted trigger with no frame by then is aborted
};

struct ModbusConfig {
  bool tcp_enabled = true;
  plc::TcpServerConfig tcp;
  plc::RtuServerConfig rtu;               // device empty: no RTU server
  plc::RegisterMapConfig map;
  plc::HandshakeConfig handshake;
};

struct OutputConfig {
  std::filesystem::path results;          // JSON Lines (docs/evaluation.md); empty: none
  std::filesystem::path overlays;         // a PNG per frame; empty: none
};

struct RecordConfig {
  bool enabled = false;                   // run: record every captured frame
  camera::RecorderConfig recorder;
};

struct LogConfig {
  std::string level = "info";             // trace, debug, info, warn, error, off
  int stats_interval_s = 10;              // the timing and counters line
  int repeat_interval_s = 10;             // a repeated event is logged once per this, with its count
};

// The read-only status page and /metrics (status_server.h). Off by default; when on, bound to the
// loopback unless bind says otherwise: the page shows the camera's picture to whoever reaches it.
struct StatusPageConfig {
  bool enabled = false;
  std::string bind_address = "127.0.0.1";  // IPv4
  int port = 8080;                         // 0: any free port (logged)
};

struct EdgeConfig {
  ModelConfig model;
  CameraConfig camera;
  TriggerConfig trigger;
  ModbusConfig modbus;
  gpio::PlcGpioConfig gpio;               // chip empty: no GPIO
  GraspConfig grasp;
  std::optional<std::vector<double>> hand_eye;  // base <- camera: x y z (m), qw qx qy qz
  OutputConfig output;
  RecordConfig record;
  LogConfig log;
  StatusPageConfig status_page;
};

// Defaults as documented; the model path and other relative paths are taken as they are (from
// the working directory).
EdgeConfig default_config();
// name: used in messages (normally the path).
Result<EdgeConfig> parse_config(std::string_view text, const std::string& name);
Result<EdgeConfig> load_config(const std::filesystem::path& path);

}  // namespace dfgap::edge
