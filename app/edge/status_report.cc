#include "app/edge/status_report.h"

#include "dataset/gapart.h"

namespace dfgap::edge {
namespace {

double ms(int64_t ns) { return double(ns) / 1e6; }

template <size_t N>
nlohmann::json vec(const std::array<double, N>& a) {
  return nlohmann::json(std::vector<double>(a.begin(), a.end()));
}

nlohmann::json frame_values(const plc::FrameValues& v, bool grasp) {
  nlohmann::json j = {{"position", vec(v.position)}, {"rotation_wxyz", vec(v.rotation)}};
  if (grasp) {
    j["pre_grasp"] = vec(v.pre_grasp);
    j["grasp"] = vec(v.grasp);
    j["gripper_wxyz"] = vec(v.gripper);
    j["motion_axis"] = vec(v.motion_axis);
    j["motion_pivot"] = vec(v.motion_pivot);
  }
  return j;
}

nlohmann::json part_json(int i, const PartResult& p, const plc::PartRecord& rec) {
  const auto cls = static_cast<PartClass>(std::clamp(p.part_class, 0, kNumPartClasses - 1));
  nlohmann::json j = {{"index", i + 1},
                      {"class", std::string(part_class_name(cls))},
                      {"class_short", std::string(part_class_short(cls))},
                      {"score", p.score},
                      {"has_pose", p.has_pose}};
  if (!p.has_pose) return j;
  j["sigma_rotation_deg"] = p.sigma_rotation_deg;
  j["sigma_translation_m"] = p.sigma_translation_m;
  j["camera"] = frame_values(rec.camera, rec.has_grasp);
  if (rec.has_base) j["base"] = frame_values(rec.base, rec.has_grasp);
  j["has_grasp"] = rec.has_grasp;
  if (rec.has_grasp) {
    j["motion_code"] = rec.motion;
    j["motion_amount"] = rec.motion_amount;
    j["motion_unit"] = rec.motion_is_rotation ? "rad" : "m";
  }
  return j;
}

}  // namespace

std::string_view camera_state_name(CameraState s) {
  switch (s) {
    case CameraState::kWaiting: return "waiting";
    case CameraState::kStreaming: return "streaming";
    case CameraState::kLost: return "lost";
    case CameraState::kEnded: return "ended";
  }
  return "unknown";
}

std::string_view plc_error_name(uint16_t code) {
  switch (static_cast<plc::ErrorCode>(code)) {
    case plc::ErrorCode::kNone: return "none";
    case plc::ErrorCode::kCameraLost: return "camera lost";
    case plc::ErrorCode::kFrameFailed: return "frame failed";
    case plc::ErrorCode::kModelFailed: return "model failed";
    case plc::ErrorCode::kTriggerTimeout: return "trigger timeout";
    case plc::ErrorCode::kConfig: return "configuration refused";
    case plc::ErrorCode::kTriggerInput: return "trigger input failed";
  }
  return "unknown";
}

nlohmann::json status_json(const StatusReport& r) {
  const StatusCounters& c = r.counters;
  nlohmann::json j;
  j["mode"] = r.mode;
  j["camera"] = {{"source", r.camera}, {"state", std::string(camera_state_name(r.camera_state))}};
  j["model"] = r.model;
  j["uptime_s"] = r.uptime_s;
  j["plc"] = {{"status", r.plc_status},
              {"online", (r.plc_status & plc::kStOnline) != 0},
              {"ready", (r.plc_status & plc::kStReady) != 0},
              {"error_code", r.plc_error},
              {"error", std::string(plc_error_name(r.plc_error))}};
  j["counters"] = {{"captured", c.captured},   {"processed", c.processed}, {"published", c.published},
                   {"dropped", c.dropped},     {"failed", c.failed},       {"parts", c.parts},
                   {"triggers", c.triggers},   {"trigger_timeouts", c.trigger_timeouts}};
  j["frames_per_second"] = r.frames_per_second;
  j["watchdog"] = {{"enabled", r.watchdog}, {"keepalives", r.keepalives}};
  nlohmann::json modbus = nlohmann::json::object();
  if (r.tcp) {
    const plc::TcpServerStats& t = r.tcp_stats;
    modbus["tcp"] = {{"port", r.tcp_port},
                     {"clients", t.active},
                     {"accepted", t.accepted},
                     {"refused_address", t.refused_address},
                     {"refused_limit", t.refused_limit},
                     {"requests", t.requests},
                     {"exceptions", t.exceptions},
                     {"dropped_timeout", t.dropped_timeout},
                     {"dropped_malformed", t.dropped_malformed},
                     {"dropped_not_reading", t.dropped_not_reading}};
  }
  if (r.rtu) {
    const plc::RtuServerStats& u = r.rtu_stats;
    modbus["rtu"] = {{"device", r.rtu_device},    {"requests", u.requests}, {"exceptions", u.exceptions},
                     {"bad_frames", u.bad_frames}, {"reopens", u.reopens}};
  }
  j["modbus"] = modbus;
  nlohmann::json log = nlohmann::json::array();
  for (const LogLine& l : r.log) log.push_back({{"unix_ms", l.unix_ms}, {"level", l.level}, {"text", l.text}});
  j["log"] = {{"total", r.log_total}, {"lines", log}};
  const ShownFrame& f = r.frame;
  if (f.id == 0) {
    j["frame"] = nullptr;
    return j;
  }
  nlohmann::json parts = nlohmann::json::array();
  for (int i = 0; i < f.count; ++i) parts.push_back(part_json(i, f.parts[size_t(i)], f.records[size_t(i)]));
  j["frame"] = {{"id", f.id},
                {"sequence", f.sequence},
                {"width", f.width},
                {"height", f.height},
                {"trigger_id", f.trigger_id},
                {"capture_unix_ms", f.t_capture_unix_ms},
                {"latency_ms", f.latency_ms},
                {"stages_ms",
                 {{"capture", ms(f.times.capture)},
                  {"preprocess", ms(f.times.preprocess)},
                  {"segmentation", ms(f.times.segmentation)},
                  {"pose", ms(f.times.pose)},
                  {"publish", ms(f.times.publish)}}},
                {"parts", parts}};
  return j;
}

}  // namespace dfgap::edge
