#include "app/edge/plc_interface.h"

#include <spdlog/spdlog.h>

namespace dfgap::edge {

PlcInterface::~PlcInterface() {
  gpio.reset();
  rtu.reset();
  tcp.reset();
  handshake.reset();
}

Result<std::unique_ptr<PlcInterface>> start_plc_interface(const EdgeConfig& config) {
  auto out = std::make_unique<PlcInterface>();
  auto hs = plc::PlcHandshake::create(config.modbus.map, config.modbus.handshake);
  if (!hs) return hs.error();
  out->handshake = std::move(*hs);
  if (config.modbus.tcp_enabled) {
    auto s = plc::ModbusTcpServer::start(config.modbus.tcp, *out->handshake);
    if (!s) return with_context("modbus tcp", s.error());
    out->tcp = std::move(*s);
    spdlog::info("modbus tcp on {}:{}", config.modbus.tcp.bind_address, out->tcp->port());
  }
  if (!config.modbus.rtu.device.empty()) {
    auto s = plc::ModbusRtuServer::start(config.modbus.rtu, *out->handshake);
    if (!s) return with_context("modbus rtu", s.error());
    out->rtu = std::move(*s);
    spdlog::info("modbus rtu on {}, {} baud, slave {}", config.modbus.rtu.device, config.modbus.rtu.baud,
                 config.modbus.rtu.slave_id);
  }
  if (!config.gpio.chip.empty()) {
    gpio::PlcGpioConfig gc = config.gpio;
    gc.log = [](const std::string& line) { spdlog::error("{}", line); };
    auto g = gpio::PlcGpio::start(gc, *out->handshake);
    if (!g) return with_context("gpio", g.error());
    out->gpio = std::move(*g);
    spdlog::info("gpio on {} (trigger '{}')", config.gpio.chip, config.gpio.trigger.name);
  }
  return out;
}

}  // namespace dfgap::edge
