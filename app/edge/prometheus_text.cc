#include "app/edge/prometheus_text.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace dfgap::edge {
namespace {

// Label values: backslash, double quote and line feed escaped, as the format asks.
std::string escaped(std::string_view v) {
  std::string out;
  for (char c : v) {
    if (c == '\\') out += "\\\\";
    else if (c == '"') out += "\\\"";
    else if (c == '\n') out += "\\n";
    else out += c;
  }
  return out;
}

std::string number(double v) {
  if (std::isnan(v)) return "NaN";
  if (std::isinf(v)) return v > 0 ? "+Inf" : "-Inf";
  // The shortest of 15 or 17 digits that reads back as v: 0.005, not 0.0050000000000000001.
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.15g", v);
  if (std::strtod(buf, nullptr) != v) std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

class Writer {
 public:
  void family(const char* name, const char* type, const char* help) {
    out_ += "# HELP ";
    out_ += name;
    out_ += ' ';
    out_ += help;
    out_ += "\n# TYPE ";
    out_ += name;
    out_ += ' ';
    out_ += type;
    out_ += '\n';
  }
  void sample(std::string_view name, const std::string& labels, double v) {
    out_ += name;
    if (!labels.empty()) out_ += "{" + labels + "}";
    out_ += ' ';
    out_ += number(v);
    out_ += '\n';
  }
  void sample(std::string_view name, const std::string& labels, uint64_t v) {
    sample(name, labels, double(v));
  }
  std::string take() { return std::move(out_); }

 private:
  std::string out_;
};

std::string label(std::string_view key, std::string_view value) {
  return std::string(key) + "=\"" + escaped(value) + "\"";
}

void histogram(Writer& w, const char* name, const std::string& labels, const HistogramCounts& h) {
  uint64_t cumulative = 0;
  const std::string sep = labels.empty() ? "" : labels + ",";
  for (size_t b = 0; b < kLatencyBucketsS.size(); ++b) {
    cumulative += h.buckets[b];
    w.sample(std::string(name) + "_bucket", sep + label("le", number(kLatencyBucketsS[b])), cumulative);
  }
  w.sample(std::string(name) + "_bucket", sep + label("le", "+Inf"), h.count);
  w.sample(std::string(name) + "_sum", labels, h.sum_s);
  w.sample(std::string(name) + "_count", labels, h.count);
}

}  // namespace

std::string prometheus_text(const StatusReport& r) {
  Writer w;
  const StatusCounters& c = r.counters;
  w.family("dfgap_edge_info", "gauge", "The service: mode, camera source and model (always 1).");
  w.sample("dfgap_edge_info", label("mode", r.mode) + "," + label("camera", r.camera), uint64_t{1});
  w.family("dfgap_edge_uptime_seconds", "gauge", "Seconds since the status page started with the service.");
  w.sample("dfgap_edge_uptime_seconds", "", r.uptime_s);

  const struct {
    const char* name;
    const char* help;
    uint64_t value;
  } counters[] = {
      {"dfgap_edge_frames_captured_total", "Frames taken from the camera (or recording) and converted to RGB.", c.captured},
      {"dfgap_edge_frames_processed_total", "Frames through the model.", c.processed},
      {"dfgap_edge_frames_published_total", "Frames whose results went to the PLC interface.", c.published},
      {"dfgap_edge_frames_dropped_total", "Frames dropped: the latest-frame policy, driver gaps and stale frames skipped.", c.dropped},
      {"dfgap_edge_frames_failed_total", "Frames whose conversion or model run failed.", c.failed},
      {"dfgap_edge_parts_total", "Parts found over all frames.", c.parts},
      {"dfgap_edge_triggers_total", "Triggers accepted and taken by the loop.", c.triggers},
      {"dfgap_edge_trigger_timeouts_total", "Accepted triggers that got no frame in time.", c.trigger_timeouts},
      {"dfgap_edge_watchdog_keepalives_total", "Watchdog keep-alives sent to the service manager.", r.keepalives},
      {"dfgap_edge_log_problems_total", "Warnings and errors logged.", r.log_total},
  };
  for (const auto& k : counters) {
    w.family(k.name, "counter", k.help);
    w.sample(k.name, "", k.value);
  }

  w.family("dfgap_edge_stage_duration_seconds", "histogram", "Time per frame in each stage of the loop.");
  for (int s = 0; s < kTimedStages; ++s)
    if (static_cast<TimedStage>(s) != TimedStage::kFrame)
      histogram(w, "dfgap_edge_stage_duration_seconds", label("stage", timed_stage_name(static_cast<TimedStage>(s))),
                r.histograms[size_t(s)]);
  w.family("dfgap_edge_frame_latency_seconds", "histogram", "Time from a frame's capture (replay: its read) to its results published.");
  histogram(w, "dfgap_edge_frame_latency_seconds", "", r.histograms[size_t(TimedStage::kFrame)]);

  w.family("dfgap_edge_camera_state", "gauge", "The camera's state: 1 for the current one.");
  for (CameraState s : kCameraStates)
    w.sample("dfgap_edge_camera_state", label("state", camera_state_name(s)), uint64_t{s == r.camera_state});
  w.family("dfgap_edge_plc_error_code", "gauge", "The error code the PLC sees (0: none; docs/modbus.md).");
  w.sample("dfgap_edge_plc_error_code", "", uint64_t{r.plc_error});
  w.family("dfgap_edge_plc_online", "gauge", "1 while the PLC interface reports camera and model up.");
  w.sample("dfgap_edge_plc_online", "", uint64_t{(r.plc_status & plc::kStOnline) != 0});

  // Modbus per client class: TCP clients and the RTU line.
  w.family("dfgap_edge_modbus_requests_total", "counter", "Modbus requests answered, per transport.");
  if (r.tcp) w.sample("dfgap_edge_modbus_requests_total", label("transport", "tcp"), r.tcp_stats.requests);
  if (r.rtu) w.sample("dfgap_edge_modbus_requests_total", label("transport", "rtu"), r.rtu_stats.requests);
  w.family("dfgap_edge_modbus_exceptions_total", "counter", "Modbus requests answered with an exception, per transport.");
  if (r.tcp) w.sample("dfgap_edge_modbus_exceptions_total", label("transport", "tcp"), r.tcp_stats.exceptions);
  if (r.rtu) w.sample("dfgap_edge_modbus_exceptions_total", label("transport", "rtu"), r.rtu_stats.exceptions);
  w.family("dfgap_edge_modbus_errors_total", "counter", "Modbus clients dropped or frames refused, per transport and kind.");
  if (r.tcp) {
    const std::string tcp = label("transport", "tcp") + ",";
    w.sample("dfgap_edge_modbus_errors_total", tcp + label("kind", "timeout"), r.tcp_stats.dropped_timeout);
    w.sample("dfgap_edge_modbus_errors_total", tcp + label("kind", "malformed"), r.tcp_stats.dropped_malformed);
    w.sample("dfgap_edge_modbus_errors_total", tcp + label("kind", "not_reading"), r.tcp_stats.dropped_not_reading);
    w.sample("dfgap_edge_modbus_errors_total", tcp + label("kind", "refused_address"), r.tcp_stats.refused_address);
    w.sample("dfgap_edge_modbus_errors_total", tcp + label("kind", "refused_limit"), r.tcp_stats.refused_limit);
  }
  if (r.rtu) {
    const std::string rtu = label("transport", "rtu") + ",";
    w.sample("dfgap_edge_modbus_errors_total", rtu + label("kind", "bad_frame"), r.rtu_stats.bad_frames);
    w.sample("dfgap_edge_modbus_errors_total", rtu + label("kind", "reopen"), r.rtu_stats.reopens);
  }
  w.family("dfgap_edge_modbus_tcp_clients", "gauge", "Modbus TCP clients connected now.");
  w.sample("dfgap_edge_modbus_tcp_clients", "", r.tcp ? r.tcp_stats.active : uint64_t{0});
  w.family("dfgap_edge_modbus_tcp_connections_total", "counter", "Modbus TCP connections accepted.");
  w.sample("dfgap_edge_modbus_tcp_connections_total", "", r.tcp ? r.tcp_stats.accepted : uint64_t{0});
  return w.take();
}

}  // namespace dfgap::edge
