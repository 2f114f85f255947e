#include "app/edge/config.h"

#include <arpa/inet.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>

#include <toml++/toml.h>

#include "app/edge/toml_reader.h"

namespace dfgap::edge {
namespace {

void read_model(TomlSection s, ModelConfig& m) {
  std::string path = m.path.string();
  s.string("path", path);
  if (path.empty()) s.fail("path", "must name the model file");
  m.path = path;
  s.integer("threads", 0, 64, m.threads);
  double threshold = -1;
  s.number("score_threshold", 0.0, 1.0, threshold);
  if (threshold >= 0) m.score_threshold = threshold;
  s.integer("max_parts", 1, plc::kMaxPartsCap, m.max_parts);
  s.finish();
}

void read_camera(TomlSection s, CameraConfig& c) {
  s.string("source", c.source);
  if (c.source.empty()) s.fail("source", "must name a source (v4l2:DEV, libcamera:[ID], replay:PATH)");
  int width = static_cast<int>(c.options.width), height = static_cast<int>(c.options.height);
  s.integer("width", 16, 8192, width);
  s.integer("height", 16, 8192, height);
  c.options.width = static_cast<uint32_t>(width);
  c.options.height = static_cast<uint32_t>(height);
  std::string format(camera::name_of(c.options.format));
  s.choice("format", {"YUYV", "UYVY", "NV12", "RGB24", "BGR24", "MJPEG"}, format);
  if (auto f = camera::format_from_name(format)) c.options.format = *f;
  int fps = static_cast<int>(c.options.fps), buffers = static_cast<int>(c.options.buffers);
  s.integer("fps", 1, 1000, fps);
  s.integer("buffers", 2, 32, buffers);
  c.options.fps = static_cast<uint32_t>(fps);
  c.options.buffers = static_cast<uint32_t>(buffers);
  s.boolean("paced", c.options.paced);
  s.boolean("loop", c.options.loop);
  s.numbers("intrinsics", {0, 4}, c.intrinsics);
  if (c.intrinsics.size() == 4 && (c.intrinsics[0] <= 0 || c.intrinsics[1] <= 0))
    s.fail("intrinsics", "fx and fy must be positive");
  s.integer("frame_timeout_ms", 10, 60000, c.frame_timeout_ms);
  s.finish();
}

void read_trigger(TomlSection s, TriggerConfig& t) {
  std::string mode = "free-run";
  s.choice("mode", {"free-run", "gpio", "modbus"}, mode);
  t.mode = mode == "gpio" ? TriggerMode::kGpio : mode == "modbus" ? TriggerMode::kModbus : TriggerMode::kFreeRun;
  s.integer("timeout_ms", 10, 600000, t.timeout_ms);
  s.finish();
}

void read_modbus(TomlSection s, ModbusConfig& m) {
  s.boolean("tcp", m.tcp_enabled);
  s.string("bind", m.tcp.bind_address);
  int port = m.tcp.port;
  s.integer("port", 0, 65535, port);
  m.tcp.port = static_cast<uint16_t>(port);
  s.integer("max_connections", 1, 500, m.tcp.max_connections);
  s.strings("allow", m.tcp.allow);
  s.boolean("allow_writes", m.tcp.allow_writes);
  s.strings("write_allow", m.tcp.write_allow);
  s.integer("request_timeout_ms", 1, 60000, m.tcp.request_timeout_ms);
  // Asked for only to say what took its place (a pause per byte let a dribbling client stay).
  int64_t byte_timeout = -1;
  s.integer("byte_timeout_ms", -1, std::numeric_limits<int64_t>::max(), byte_timeout);
  if (byte_timeout != -1)
    s.fail("byte_timeout_ms", "replaced by request_timeout_ms, the deadline for a whole request (1..60000)");
  s.integer("send_timeout_ms", 1, 60000, m.tcp.send_timeout_ms);
  s.integer("idle_timeout_s", 0, 86400, m.tcp.idle_timeout_s);
  s.integer("max_parts", 1, plc::kMaxPartsCap, m.map.max_parts);
  std::string order(plc::word_order_name(m.map.word_order));
  s.choice("word_order", {"ABCD", "CDAB", "BADC", "DCBA"}, order);
  if (auto o = plc::word_order_from_name(order)) m.map.word_order = *o;
  s.boolean("latch_results", m.handshake.latch_results);
  s.boolean("trigger_enabled_at_start", m.handshake.trigger_enabled_at_start);
  s.integer("heartbeat_ms", 10, 60000, m.handshake.heartbeat_ms);

  TomlSection r = s.section("rtu");
  r.string("device", m.rtu.device);
  r.integer("baud", 300, 4000000, m.rtu.baud);
  std::string parity(1, m.rtu.parity);
  r.choice("parity", {"N", "E", "O"}, parity);
  m.rtu.parity = parity[0];
  r.integer("data_bits", 5, 8, m.rtu.data_bits);
  r.integer("stop_bits", 1, 2, m.rtu.stop_bits);
  r.integer("slave_id", 1, 247, m.rtu.slave_id);
  r.boolean("rs485", m.rtu.rs485);
  r.choice("rts", {"none", "up", "down"}, m.rtu.rts);
  r.integer("byte_timeout_ms", 1, 60000, m.rtu.byte_timeout_ms);
  m.rtu.allow_writes = m.tcp.allow_writes;
  // The servers' own checks, so that check-config refuses exactly what run's start-up would.
  plc::ModbusTcpServer::check(m.tcp, [&](std::string_view key, const std::string& message) { s.fail(key, message); });
  if (!m.rtu.device.empty())
    plc::ModbusRtuServer::check(m.rtu, [&](std::string_view key, const std::string& message) { r.fail(key, message); });
  r.finish();
  s.finish();
}

void read_gpio(TomlSection s, gpio::PlcGpioConfig& g) {
  s.string("chip", g.chip);
  s.string("consumer", g.consumer);
  s.string("trigger_line", g.trigger.name);
  s.boolean("trigger_active_low", g.trigger.active_low);
  std::string edge = "rising", bias = "as-is";
  s.choice("trigger_edge", {"rising", "falling", "both"}, edge);
  if (auto e = gpio::trigger_edge_from_name(edge)) g.trigger_edge = *e;
  s.choice("trigger_bias", {"as-is", "disable", "pull-up", "pull-down"}, bias);
  if (auto b = gpio::bias_from_name(bias)) g.trigger_bias = *b;
  s.integer("debounce_ms", 0, 10000, g.debounce_ms);
  s.string("ready_line", g.ready.name);
  s.string("busy_line", g.busy.name);
  s.string("valid_line", g.result_valid.name);
  s.string("error_line", g.error.name);
  bool active_low = false;
  s.boolean("outputs_active_low", active_low);
  for (auto* line : {&g.ready, &g.busy, &g.result_valid, &g.error}) line->active_low = active_low;
  s.integer("valid_pulse_ms", 0, 10000, g.result_valid_pulse_ms);
  s.finish();
}

void read_grasp(TomlSection s, GraspConfig& g, std::optional<std::vector<double>>& hand_eye) {
  s.number("pre_grasp_distance", 0.0, 2.0, g.pre_grasp_distance);
  s.number("edge_inset", 0.0, 1.0, g.edge_inset);
  s.number("handle_pull", 0.0, 2.0, g.handle_pull);
  s.number("drawer_pull", 0.0, 2.0, g.drawer_pull);
  s.number("press_depth", 0.0, 0.5, g.press_depth);
  double open_deg = g.open_angle * 180 / std::numbers::pi, knob_deg = g.knob_turn * 180 / std::numbers::pi;
  s.number("open_angle_deg", 0.0, 180.0, open_deg);
  s.number("knob_turn_deg", 0.0, 720.0, knob_deg);
  g.open_angle = open_deg * std::numbers::pi / 180;
  g.knob_turn = knob_deg * std::numbers::pi / 180;
  std::vector<double> he;
  s.numbers("hand_eye", {0, 7}, he);
  if (he.size() == 7) {
    const double norm = std::sqrt(he[3] * he[3] + he[4] * he[4] + he[5] * he[5] + he[6] * he[6]);
    if (std::abs(norm - 1) > 1e-3) s.fail("hand_eye", "the quaternion qw qx qy qz must be unit (norm is " + std::to_string(norm) + ")");
    else hand_eye = he;
  }
  s.finish();
}

void read_output(TomlSection s, OutputConfig& o) {
  std::string results = o.results.string(), overlays = o.overlays.string();
  s.string("results", results);
  s.string("overlays", overlays);
  o.results = results;
  o.overlays = overlays;
  s.finish();
}

void read_record(TomlSection s, RecordConfig& r) {
  s.boolean("enabled", r.enabled);
  std::string dir = r.recorder.dir.string();
  s.string("dir", dir);
  r.recorder.dir = dir;
  if (r.enabled && dir.empty()) s.fail("dir", "must name the recording directory when record.enabled is true");
  int64_t segment = static_cast<int64_t>(r.recorder.segment_bytes), max = static_cast<int64_t>(r.recorder.max_bytes),
          min_free = static_cast<int64_t>(r.recorder.min_free_bytes);
  s.integer("segment_bytes", int64_t{1} << 16, int64_t{1} << 40, segment);
  s.integer("max_bytes", int64_t{1} << 16, int64_t{1} << 50, max);
  s.integer("min_free_bytes", 0, int64_t{1} << 50, min_free);
  if (max < segment) s.fail("max_bytes", "must be at least segment_bytes (" + std::to_string(segment) + ")");
  r.recorder.segment_bytes = static_cast<uint64_t>(segment);
  r.recorder.max_bytes = static_cast<uint64_t>(max);
  r.recorder.min_free_bytes = static_cast<uint64_t>(min_free);
  s.boolean("sync_every_frame", r.recorder.sync_every_frame);
  s.finish();
}

void read_log(TomlSection s, LogConfig& l) {
  s.choice("level", {"trace", "debug", "info", "warn", "error", "off"}, l.level);
  s.integer("stats_interval_s", 0, 86400, l.stats_interval_s);
  s.integer("repeat_interval_s", 0, 86400, l.repeat_interval_s);
  s.finish();
}

void read_status_page(TomlSection s, StatusPageConfig& p) {
  s.boolean("enabled", p.enabled);
  s.string("bind", p.bind_address);
  in_addr address{};
  if (::inet_pton(AF_INET, p.bind_address.c_str(), &address) != 1)
    s.fail("bind", "\"" + p.bind_address + "\" is not an IPv4 address (127.0.0.1: this machine only; 0.0.0.0: every interface)");
  s.integer("port", 0, 65535, p.port);
  s.finish();
}

}  // namespace

EdgeConfig default_config() { return EdgeConfig{}; }

Result<EdgeConfig> parse_config(std::string_view text, const std::string& name) {
  toml::table root;
  try {
    root = toml::parse(text, name);
  } catch (const toml::parse_error& e) {
    const auto& b = e.source().begin;
    return Error{name + ":" + std::to_string(b.line) + ":" + std::to_string(b.column) + ": " +
                 std::string(e.description())};
  }
  EdgeConfig c = default_config();
  TomlErrors errors;
  TomlSection top(&root, "", name, errors);
  read_model(top.section("model"), c.model);
  read_camera(top.section("camera"), c.camera);
  read_trigger(top.section("trigger"), c.trigger);
  read_modbus(top.section("modbus"), c.modbus);
  read_gpio(top.section("gpio"), c.gpio);
  read_grasp(top.section("grasp"), c.grasp, c.hand_eye);
  read_output(top.section("output"), c.output);
  read_record(top.section("record"), c.record);
  read_log(top.section("log"), c.log);
  read_status_page(top.section("status_page"), c.status_page);
  top.finish();
  if (c.trigger.mode == TriggerMode::kGpio && (c.gpio.chip.empty() || c.gpio.trigger.name.empty()))
    top.section("trigger").fail("mode", "\"gpio\" needs gpio.chip and gpio.trigger_line");
  if (c.trigger.mode == TriggerMode::kModbus && !c.modbus.tcp_enabled && c.modbus.rtu.device.empty())
    top.section("trigger").fail("mode", "\"modbus\" needs modbus.tcp = true or modbus.rtu.device");
  if (!errors.empty()) return errors.error();
  return c;
}

Result<EdgeConfig> load_config(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{path.string() + ": cannot read the configuration"};
  std::ostringstream text;
  text << in.rdbuf();
  return parse_config(text.str(), path.string());
}

}  // namespace dfgap::edge
