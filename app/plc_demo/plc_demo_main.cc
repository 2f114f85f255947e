// dfgap-plc-demo: serves the PLC register map (docs/modbus.md) over Modbus TCP (and RTU, GPIO)
// with synthetic part results, so the handshake can be tried from a PLC, mbpoll or pymodbus
// without a camera or model. Triggered mode answers each accepted trigger after --process-ms;
// continuous mode publishes every --period-ms.
#include <atomic>
#include <cmath>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include "app/grasp/grasp_target.h"
#include "hal/gpio/plc_gpio.h"
#include "hal/plc/modbus_rtu_server.h"
#include "hal/plc/modbus_tcp_server.h"
#include "hal/plc/plc_handshake.h"
#include "app/plc_demo/synthetic_parts.h"

namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

int fail(const std::string& message) {
  std::cerr << "dfgap-plc-demo: " << message << "\n";
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace dfgap;
  using Clock = std::chrono::steady_clock;
  CLI::App app{"Serve the DFGAP PLC register map with synthetic part results (docs/modbus.md)."};
  plc::RegisterMapConfig map_config;
  plc::HandshakeConfig hs;
  plc::TcpServerConfig tcp;
  plc::RtuServerConfig rtu;
  std::string parity = "E";
  std::string word_order = "ABCD", mode = "triggered";
  int parts = 3, process_ms = 50, period_ms = 200;
  bool no_tcp = false, read_only = false, no_latch = false;
  std::vector<double> hand_eye;
  gpio::PlcGpioConfig gpio_config;
  std::string trigger_edge = "rising", trigger_bias = "as-is";
  bool outputs_active_low = false;
  tcp.bind_address = "127.0.0.1";
  tcp.port = 1502;
  app.add_option("--bind", tcp.bind_address, "Modbus TCP address to listen on")->capture_default_str();
  app.add_option("--port", tcp.port, "Modbus TCP port (0: any free one, printed)")->capture_default_str();
  app.add_flag("--no-tcp", no_tcp, "No Modbus TCP server");
  app.add_option("--max-connections", tcp.max_connections, "Concurrent TCP clients")->capture_default_str();
  app.add_option("--allow", tcp.allow, "Admit only these clients (a.b.c.d or a.b.c.d/n; repeat)");
  app.add_option("--write-allow", tcp.write_allow,
                 "Only these clients may write the control block (default here: every admitted client)");
  app.add_flag("--read-only", read_only, "Refuse every write (exception 1)");
  app.add_option("--request-timeout-ms", tcp.request_timeout_ms, "Deadline for a whole request")->capture_default_str();
  app.add_option("--send-timeout-ms", tcp.send_timeout_ms, "Drop a client that stops reading")->capture_default_str();
  app.add_option("--idle-timeout-s", tcp.idle_timeout_s, "Drop silent TCP clients (0: never)")->capture_default_str();
  app.add_option("--rtu", rtu.device, "Also serve Modbus RTU on this serial device");
  app.add_option("--baud", rtu.baud, "RTU baud rate")->capture_default_str();
  app.add_option("--parity", parity, "RTU parity: N, E or O")->capture_default_str();
  app.add_option("--data-bits", rtu.data_bits, "RTU data bits")->capture_default_str();
  app.add_option("--stop-bits", rtu.stop_bits, "RTU stop bits")->capture_default_str();
  app.add_option("--slave", rtu.slave_id, "RTU slave id")->capture_default_str();
  app.add_flag("--rs485", rtu.rs485, "Put the serial driver in RS-485 mode (TIOCSRS485)");
  app.add_option("--rts", rtu.rts, "RTU software RTS: none, up, down")->capture_default_str();
  app.add_option("--gpio-chip", gpio_config.chip, "GPIO chip (name, label, path or number)");
  app.add_option("--trigger-line", gpio_config.trigger.name, "GPIO trigger input line");
  app.add_flag("--trigger-active-low", gpio_config.trigger.active_low, "The trigger is active low");
  app.add_option("--trigger-edge", trigger_edge, "rising, falling or both")->capture_default_str();
  app.add_option("--trigger-bias", trigger_bias, "as-is, disable, pull-up, pull-down")->capture_default_str();
  app.add_option("--debounce-ms", gpio_config.debounce_ms, "Trigger debounce (0: none)")->capture_default_str();
  app.add_option("--ready-line", gpio_config.ready.name, "GPIO output: READY");
  app.add_option("--busy-line", gpio_config.busy.name, "GPIO output: BUSY");
  app.add_option("--valid-line", gpio_config.result_valid.name, "GPIO output: RESULT_VALID");
  app.add_option("--error-line", gpio_config.error.name, "GPIO output: ERROR");
  app.add_option("--valid-pulse-ms", gpio_config.result_valid_pulse_ms,
                 "RESULT_VALID output as a pulse this long per result (0: level)")->capture_default_str();
  app.add_flag("--outputs-active-low", outputs_active_low, "Drive the outputs active low");
  app.add_option("--max-parts", map_config.max_parts, "Part records per result (1-16)")->capture_default_str();
  app.add_option("--word-order", word_order, "32-bit word order: ABCD, CDAB, BADC, DCBA")->capture_default_str();
  app.add_option("--parts", parts, "Synthetic parts per result (0-16)")->capture_default_str();
  app.add_option("--hand-eye", hand_eye, "Camera pose in the robot base: x,y,z (m),qw,qx,qy,qz")
      ->delimiter(',')->expected(7);
  app.add_option("--mode", mode, "triggered or continuous")->capture_default_str();
  app.add_option("--process-ms", process_ms, "Triggered: time from trigger to result")->capture_default_str();
  app.add_option("--period-ms", period_ms, "Continuous: time between results")->capture_default_str();
  app.add_flag("--no-latch", no_latch, "Do not hold a valid result until it is acknowledged");
  app.add_flag("--trigger-enabled", hs.trigger_enabled_at_start, "Start with TRIGGER_ENABLE set");
  app.add_option("--heartbeat-ms", hs.heartbeat_ms, "Heartbeat register period")->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  auto order = plc::word_order_from_name(word_order);
  if (!order) return fail(order.error().message);
  map_config.word_order = *order;
  hs.latch_results = !no_latch;
  tcp.allow_writes = !read_only;
  // A test peer on the loopback: unlike the service, which admits no writer until named.
  if (tcp.write_allow.empty()) tcp.write_allow = {"0.0.0.0/0"};
  rtu.allow_writes = !read_only;
  if (parity.size() != 1) return fail("--parity: N, E or O");
  rtu.parity = parity[0];
  if (mode != "triggered" && mode != "continuous") return fail("--mode: triggered or continuous");

  std::optional<Eigen::Isometry3d> base_from_camera;
  if (!hand_eye.empty()) {
    const Eigen::Quaterniond q(hand_eye[3], hand_eye[4], hand_eye[5], hand_eye[6]);
    if (std::abs(q.norm() - 1) > 1e-3) return fail("--hand-eye: the quaternion must be unit");
    base_from_camera = Eigen::Isometry3d::Identity();
    base_from_camera->rotate(q.normalized());
    base_from_camera->pretranslate(Eigen::Vector3d(hand_eye[0], hand_eye[1], hand_eye[2]));
  }
  const GraspConfig grasp;

  auto plc = plc::PlcHandshake::create(map_config, hs);
  if (!plc) return fail(plc.error().message);
  std::unique_ptr<plc::ModbusTcpServer> tcp_server;
  if (!no_tcp) {
    auto s = plc::ModbusTcpServer::start(tcp, **plc);
    if (!s) return fail(s.error().message);
    tcp_server = std::move(*s);
    std::cout << "dfgap-plc-demo: modbus tcp on " << tcp.bind_address << ":" << tcp_server->port() << std::endl;
  }
  std::unique_ptr<plc::ModbusRtuServer> rtu_server;
  if (!rtu.device.empty()) {
    auto s = plc::ModbusRtuServer::start(rtu, **plc);
    if (!s) return fail(s.error().message);
    rtu_server = std::move(*s);
    std::cout << "dfgap-plc-demo: modbus rtu on " << rtu.device << ", " << rtu.baud << " " << rtu.data_bits
              << rtu.parity << rtu.stop_bits << ", slave " << rtu.slave_id << std::endl;
  }
  std::unique_ptr<gpio::PlcGpio> gpio_lines;
  if (!gpio_config.chip.empty()) {
    auto edge = gpio::trigger_edge_from_name(trigger_edge);
    if (!edge) return fail(edge.error().message);
    gpio_config.trigger_edge = *edge;
    auto bias = gpio::bias_from_name(trigger_bias);
    if (!bias) return fail(bias.error().message);
    gpio_config.trigger_bias = *bias;
    for (auto* line : {&gpio_config.ready, &gpio_config.busy, &gpio_config.result_valid, &gpio_config.error})
      line->active_low = outputs_active_low;
    auto g = gpio::PlcGpio::start(gpio_config, **plc);
    if (!g) return fail(g.error().message);
    gpio_lines = std::move(*g);
    std::cout << "dfgap-plc-demo: gpio on " << gpio_config.chip << ", trigger '" << gpio_config.trigger.name
              << "' (" << trigger_edge << ", debounce " << gpio_config.debounce_ms << " ms)" << std::endl;
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  (*plc)->set_online(true);
  std::cout << "dfgap-plc-demo: online, " << mode << ", " << parts << " parts, word order "
            << word_order << std::endl;

  const auto start = Clock::now();
  plc::ResultSnapshot snapshot;
  uint32_t frame_seq = 0;
  auto publish = [&](uint32_t trigger_id, Clock::time_point captured) {
    snapshot.trigger_id = trigger_id;
    snapshot.frame_seq = ++frame_seq;
    snapshot.capture_ms = static_cast<uint32_t>(
        std::chrono::duration_cast<std::chrono::milliseconds>(captured - start).count());
    snapshot.capture_unix_ms = static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::milliseconds>(
        std::chrono::system_clock::now().time_since_epoch() - (Clock::now() - captured)).count());
    demo::fill_synthetic_parts(parts, grasp, base_from_camera, snapshot);
    snapshot.latency_us = static_cast<uint32_t>(
        std::chrono::duration_cast<std::chrono::microseconds>(Clock::now() - captured).count());
    (*plc)->publish(snapshot);
  };
  auto next = Clock::now();
  while (!g_stop) {
    if (mode == "triggered") {
      const auto trigger = (*plc)->wait_trigger(std::chrono::milliseconds(100));
      if (!trigger) continue;
      const auto captured = Clock::now();
      std::this_thread::sleep_for(std::chrono::milliseconds(process_ms));
      publish(*trigger, captured);
    } else {
      next += std::chrono::milliseconds(period_ms);
      std::this_thread::sleep_until(next);
      publish(0, Clock::now());
    }
  }
  if (tcp_server) {
    const auto st = tcp_server->stats();
    std::cout << "dfgap-plc-demo: stopping; tcp accepted " << st.accepted << ", requests " << st.requests
              << ", exceptions " << st.exceptions << ", refused " << st.refused_address + st.refused_limit
              << " (address " << st.refused_address << ", no thread " << st.refused_limit << "), evicted "
              << st.evicted << ", dropped: idle " << st.dropped_idle << ", timeout "
              << st.dropped_timeout << ", malformed " << st.dropped_malformed << ", not reading "
              << st.dropped_not_reading << std::endl;
  }
  if (gpio_lines) {
    const auto st = gpio_lines->stats();
    std::cout << "dfgap-plc-demo: gpio edges " << st.edges << ", triggers " << st.triggers << ", accepted "
              << st.accepted << ", missed " << st.missed << ", pulses " << st.pulses << std::endl;
  }
  if (rtu_server) {
    const auto st = rtu_server->stats();
    std::cout << "dfgap-plc-demo: rtu requests " << st.requests << ", exceptions " << st.exceptions
              << ", bad frames " << st.bad_frames << ", reopens " << st.reopens << std::endl;
  }
  return 0;
}
