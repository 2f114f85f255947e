#include "app/edge/config.h"

#include <cstdlib>
#include <string>

#include <gtest/gtest.h>

namespace dfgap::edge {
namespace {

std::string source_dir() {
  const char* d = std::getenv("DFGAP_SOURCE_DIR");
  return d ? d : ".";
}

std::string error_of(const std::string& text) {
  Result<EdgeConfig> c = parse_config(text, "t.toml");
  EXPECT_FALSE(c.ok()) << "accepted:\n" << text;
  return c.ok() ? "" : c.error().message;
}

// The shipped example documents every default: parsing it must give exactly default_config().
TEST(EdgeConfig, ShippedExampleIsTheDefaults) {
  Result<EdgeConfig> c = load_config(source_dir() + "/app/edge/example.toml");
  ASSERT_TRUE(c.ok()) << c.error().message;
  const EdgeConfig d = default_config();
  EXPECT_EQ(c->model.path, d.model.path);
  EXPECT_EQ(c->model.threads, d.model.threads);
  EXPECT_EQ(c->model.score_threshold, d.model.score_threshold);
  EXPECT_EQ(c->model.max_parts, d.model.max_parts);
  EXPECT_EQ(c->camera.source, d.camera.source);
  EXPECT_EQ(c->camera.options.width, d.camera.options.width);
  EXPECT_EQ(c->camera.options.height, d.camera.options.height);
  EXPECT_EQ(c->camera.options.format, d.camera.options.format);
  EXPECT_EQ(c->camera.options.fps, d.camera.options.fps);
  EXPECT_EQ(c->camera.options.buffers, d.camera.options.buffers);
  EXPECT_EQ(c->camera.options.paced, d.camera.options.paced);
  EXPECT_EQ(c->camera.options.loop, d.camera.options.loop);
  EXPECT_EQ(c->camera.intrinsics, d.camera.intrinsics);
  EXPECT_EQ(c->camera.frame_timeout_ms, d.camera.frame_timeout_ms);
  EXPECT_EQ(c->trigger.mode, d.trigger.mode);
  EXPECT_EQ(c->trigger.timeout_ms, d.trigger.timeout_ms);
  EXPECT_EQ(c->modbus.tcp_enabled, d.modbus.tcp_enabled);
  EXPECT_EQ(c->modbus.tcp.bind_address, d.modbus.tcp.bind_address);
  EXPECT_EQ(c->modbus.tcp.port, d.modbus.tcp.port);
  EXPECT_EQ(c->modbus.tcp.max_connections, d.modbus.tcp.max_connections);
  EXPECT_EQ(c->modbus.tcp.allow, d.modbus.tcp.allow);
  EXPECT_EQ(c->modbus.tcp.allow_writes, d.modbus.tcp.allow_writes);
  EXPECT_EQ(c->modbus.tcp.write_allow, d.modbus.tcp.write_allow);
  EXPECT_EQ(c->modbus.tcp.request_timeout_ms, d.modbus.tcp.request_timeout_ms);
  EXPECT_EQ(c->modbus.tcp.send_timeout_ms, d.modbus.tcp.send_timeout_ms);
  EXPECT_EQ(c->modbus.tcp.idle_timeout_s, d.modbus.tcp.idle_timeout_s);
  EXPECT_EQ(c->modbus.map.max_parts, d.modbus.map.max_parts);
  EXPECT_EQ(c->modbus.map.word_order, d.modbus.map.word_order);
  EXPECT_EQ(c->modbus.handshake.latch_results, d.modbus.handshake.latch_results);
  EXPECT_EQ(c->modbus.handshake.trigger_enabled_at_start, d.modbus.handshake.trigger_enabled_at_start);
  EXPECT_EQ(c->modbus.handshake.heartbeat_ms, d.modbus.handshake.heartbeat_ms);
  EXPECT_EQ(c->modbus.rtu.device, d.modbus.rtu.device);
  EXPECT_EQ(c->modbus.rtu.baud, d.modbus.rtu.baud);
  EXPECT_EQ(c->modbus.rtu.parity, d.modbus.rtu.parity);
  EXPECT_EQ(c->modbus.rtu.data_bits, d.modbus.rtu.data_bits);
  EXPECT_EQ(c->modbus.rtu.stop_bits, d.modbus.rtu.stop_bits);
  EXPECT_EQ(c->modbus.rtu.slave_id, d.modbus.rtu.slave_id);
  EXPECT_EQ(c->modbus.rtu.rs485, d.modbus.rtu.rs485);
  EXPECT_EQ(c->modbus.rtu.rts, d.modbus.rtu.rts);
  EXPECT_EQ(c->modbus.rtu.byte_timeout_ms, d.modbus.rtu.byte_timeout_ms);
  EXPECT_EQ(c->gpio.chip, d.gpio.chip);
  EXPECT_EQ(c->gpio.consumer, d.gpio.consumer);
  EXPECT_EQ(c->gpio.trigger.name, d.gpio.trigger.name);
  EXPECT_EQ(c->gpio.trigger.active_low, d.gpio.trigger.active_low);
  EXPECT_EQ(c->gpio.trigger_edge, d.gpio.trigger_edge);
  EXPECT_EQ(c->gpio.trigger_bias, d.gpio.trigger_bias);
  EXPECT_EQ(c->gpio.debounce_ms, d.gpio.debounce_ms);
  EXPECT_EQ(c->gpio.ready.name, d.gpio.ready.name);
  EXPECT_EQ(c->gpio.result_valid.active_low, d.gpio.result_valid.active_low);
  EXPECT_EQ(c->gpio.result_valid_pulse_ms, d.gpio.result_valid_pulse_ms);
  EXPECT_DOUBLE_EQ(c->grasp.pre_grasp_distance, d.grasp.pre_grasp_distance);
  EXPECT_DOUBLE_EQ(c->grasp.edge_inset, d.grasp.edge_inset);
  EXPECT_DOUBLE_EQ(c->grasp.handle_pull, d.grasp.handle_pull);
  EXPECT_DOUBLE_EQ(c->grasp.drawer_pull, d.grasp.drawer_pull);
  EXPECT_DOUBLE_EQ(c->grasp.press_depth, d.grasp.press_depth);
  EXPECT_NEAR(c->grasp.open_angle, d.grasp.open_angle, 1e-12);
  EXPECT_NEAR(c->grasp.knob_turn, d.grasp.knob_turn, 1e-12);
  EXPECT_EQ(c->hand_eye.has_value(), d.hand_eye.has_value());
  EXPECT_EQ(c->output.results, d.output.results);
  EXPECT_EQ(c->output.overlays, d.output.overlays);
  EXPECT_EQ(c->record.enabled, d.record.enabled);
  EXPECT_EQ(c->record.recorder.dir, d.record.recorder.dir);
  EXPECT_EQ(c->record.recorder.segment_bytes, d.record.recorder.segment_bytes);
  EXPECT_EQ(c->record.recorder.max_bytes, d.record.recorder.max_bytes);
  EXPECT_EQ(c->record.recorder.min_free_bytes, d.record.recorder.min_free_bytes);
  EXPECT_EQ(c->record.recorder.sync_every_frame, d.record.recorder.sync_every_frame);
  EXPECT_EQ(c->log.level, d.log.level);
  EXPECT_EQ(c->log.stats_interval_s, d.log.stats_interval_s);
  EXPECT_EQ(c->log.repeat_interval_s, d.log.repeat_interval_s);
  EXPECT_EQ(c->status_page.enabled, d.status_page.enabled);
  EXPECT_EQ(c->status_page.bind_address, d.status_page.bind_address);
  EXPECT_EQ(c->status_page.port, d.status_page.port);
}

// Installed as it ships, the page is off and would listen on the loopback only.
TEST(EdgeConfig, StatusPageIsOffAndOnTheLoopbackByDefault) {
  const EdgeConfig d = default_config();
  EXPECT_FALSE(d.status_page.enabled);
  EXPECT_EQ(d.status_page.bind_address, "127.0.0.1");
}

TEST(EdgeConfig, StatusPageSectionIsRead) {
  Result<EdgeConfig> c = parse_config("[status_page]\nenabled = true\nbind = \"0.0.0.0\"\nport = 0\n", "t.toml");
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_TRUE(c->status_page.enabled);
  EXPECT_EQ(c->status_page.bind_address, "0.0.0.0");
  EXPECT_EQ(c->status_page.port, 0);
  Result<EdgeConfig> bad = parse_config("[status_page]\nbind = \"localhost\"\nport = 70000\ncolour = 1\n", "t.toml");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("t.toml:2"), std::string::npos) << bad.error().message;
  EXPECT_NE(bad.error().message.find("status_page.bind"), std::string::npos) << bad.error().message;
  EXPECT_NE(bad.error().message.find("not an IPv4 address"), std::string::npos) << bad.error().message;
  EXPECT_NE(bad.error().message.find("status_page.port"), std::string::npos) << bad.error().message;
  EXPECT_NE(bad.error().message.find("status_page.colour"), std::string::npos) << bad.error().message;
}

TEST(EdgeConfig, ValuesAreRead) {
  Result<EdgeConfig> c = parse_config(
      "[model]\nthreads = 2\nscore_threshold = 0.01\n[camera]\nsource = \"replay:x\"\nformat = \"NV12\"\n"
      "intrinsics = [500, 500.5, 159.5, 159.5]\n[trigger]\nmode = \"modbus\"\n[modbus]\nport = 1502\n"
      "word_order = \"CDAB\"\nallow = [\"127.0.0.1\"]\n[modbus.rtu]\nparity = \"N\"\n"
      "[grasp]\nhand_eye = [0.1, 0, 1, 1, 0, 0, 0]\n[log]\nlevel = \"debug\"\n",
      "t.toml");
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ(c->model.threads, 2);
  EXPECT_NEAR(*c->model.score_threshold, 0.01, 1e-12);
  EXPECT_EQ(c->camera.source, "replay:x");
  EXPECT_EQ(c->camera.options.format, camera::PixelFormat::kNV12);
  EXPECT_EQ(c->camera.intrinsics, (std::vector<double>{500, 500.5, 159.5, 159.5}));
  EXPECT_EQ(c->trigger.mode, TriggerMode::kModbus);
  EXPECT_EQ(c->modbus.tcp.port, 1502);
  EXPECT_EQ(c->modbus.map.word_order, plc::WordOrder::kCDAB);
  EXPECT_EQ(c->modbus.tcp.allow, (std::vector<std::string>{"127.0.0.1"}));
  EXPECT_EQ(c->modbus.rtu.parity, 'N');
  ASSERT_TRUE(c->hand_eye.has_value());
  EXPECT_EQ(c->hand_eye->size(), 7u);
  EXPECT_EQ(c->log.level, "debug");
}

TEST(EdgeConfig, UnknownKeyNamesKeyAndLine) {
  EXPECT_EQ(error_of("[modbus]\nport = 1502\nprot = 5\n"), "t.toml:3:8: modbus.prot: unknown key");
  EXPECT_EQ(error_of("[modbus.rtu]\nbaud = 9600\nbaudrate = 1\n"), "t.toml:3:12: modbus.rtu.baudrate: unknown key");
  EXPECT_EQ(error_of("[cammera]\nfps = 30\n"), "t.toml:1:1: cammera: unknown key");
}

TEST(EdgeConfig, WrongTypeNamesKeyAndLine) {
  EXPECT_EQ(error_of("[modbus]\n\nport = \"502\"\n"), "t.toml:3:8: modbus.port: must be an integer, not a string");
  EXPECT_EQ(error_of("[camera]\nintrinsics = [1, \"a\", 3, 4]\n"),
            "t.toml:2:14: camera.intrinsics: element 1 must be a number, not a string");
  EXPECT_EQ(error_of("model = 3\n"), "t.toml:1:9: model: must be a table, not an integer");
  EXPECT_EQ(error_of("[gpio]\ntrigger_active_low = 1\n"),
            "t.toml:2:22: gpio.trigger_active_low: must be true or false, not an integer");
}

TEST(EdgeConfig, ImpossibleValueNamesKeyAndLine) {
  EXPECT_EQ(error_of("[modbus]\nport = 70000\n"), "t.toml:2:8: modbus.port: must be 0..65535 (is 70000)");
  EXPECT_EQ(error_of("[model]\nmax_parts = 17\n"), "t.toml:2:13: model.max_parts: must be 1..16 (is 17)");
  EXPECT_EQ(error_of("[model]\nscore_threshold = 1.5\n"),
            "t.toml:2:19: model.score_threshold: must be 0..1 (is 1.5)");
  EXPECT_EQ(error_of("[camera]\nformat = \"XRGB\"\n"),
            "t.toml:2:10: camera.format: must be one of \"YUYV\", \"UYVY\", \"NV12\", \"RGB24\", \"BGR24\", \"MJPEG\" (is \"XRGB\")");
  EXPECT_EQ(error_of("[camera]\nintrinsics = [1, 2, 3]\n"),
            "t.toml:2:14: camera.intrinsics: must hold 0 or 4 numbers (holds 3)");
  EXPECT_EQ(error_of("[grasp]\nhand_eye = [0, 0, 0, 2, 0, 0, 0]\n"),
            "t.toml:2:12: grasp.hand_eye: the quaternion qw qx qy qz must be unit (norm is 2.000000)");
  EXPECT_EQ(error_of("[record]\nenabled = true\n"),
            "t.toml: record.dir: must name the recording directory when record.enabled is true");
  EXPECT_EQ(error_of("[trigger]\nmode = \"gpio\"\n"),
            "t.toml:2:8: trigger.mode: \"gpio\" needs gpio.chip and gpio.trigger_line");
}

TEST(EdgeConfig, EveryErrorIsReported) {
  EXPECT_EQ(error_of("[modbus]\nport = -1\nmax_parts = 0\n[log]\nlevel = \"loud\"\n"),
            "t.toml:2:8: modbus.port: must be 0..65535 (is -1)\n"
            "t.toml:3:13: modbus.max_parts: must be 1..16 (is 0)\n"
            "t.toml:5:9: log.level: must be one of \"trace\", \"debug\", \"info\", \"warn\", \"error\", \"off\" (is \"loud\")");
}

TEST(EdgeConfig, SyntaxErrorNamesLine) {
  const std::string e = error_of("[model]\nthreads = = 2\n");
  EXPECT_EQ(e.rfind("t.toml:2:", 0), 0u) << e;
}

TEST(EdgeConfig, MissingFileIsAnError) {
  Result<EdgeConfig> c = load_config("/nonexistent/dfgap-edge.toml");
  ASSERT_FALSE(c.ok());
  EXPECT_EQ(c.error().message, "/nonexistent/dfgap-edge.toml: cannot read the configuration");
}

}  // namespace
}  // namespace dfgap::edge
