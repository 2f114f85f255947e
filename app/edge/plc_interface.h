#pragma once
// The PLC side as the configuration asks for it: the register handshake, the Modbus TCP and RTU
// servers and the GPIO lines, started together and stopped in reverse (GPIO outputs inactive).
#include <memory>

#include "app/edge/config.h"
#include "common/result.h"
#include "hal/gpio/plc_gpio.h"
#include "hal/plc/modbus_rtu_server.h"
#include "hal/plc/modbus_tcp_server.h"
#include "hal/plc/plc_handshake.h"

namespace dfgap::edge {

struct PlcInterface {
  std::unique_ptr<plc::PlcHandshake> handshake;
  std::unique_ptr<plc::ModbusTcpServer> tcp;
  std::unique_ptr<plc::ModbusRtuServer> rtu;
  std::unique_ptr<gpio::PlcGpio> gpio;
  ~PlcInterface();  // GPIO, then the servers, then the handshake
};

// Each server is logged with its address as it starts. Error: the first that failed.
Result<std::unique_ptr<PlcInterface>> start_plc_interface(const EdgeConfig& config);

}  // namespace dfgap::edge
