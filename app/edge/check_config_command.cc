// dfgap-edge check-config: a configuration checked as the service would load it, nothing started.
#include <cstdio>
#include <string>

#include "app/edge/commands.h"
#include "app/edge/config.h"

namespace dfgap::edge {

int check_config_command(const std::filesystem::path& path) {
  Result<EdgeConfig> c = load_config(path);
  if (!c) {
    std::fprintf(stderr, "%s\n", c.error().message.c_str());
    return 2;
  }
  const char* mode = c->trigger.mode == TriggerMode::kFreeRun ? "free-run"
                     : c->trigger.mode == TriggerMode::kGpio  ? "gpio"
                                                              : "modbus";
  const std::string page = c->status_page.enabled
                               ? c->status_page.bind_address + ":" + std::to_string(c->status_page.port)
                               : "off";
  std::printf("%s: ok (model %s, camera %s %ux%u, trigger %s, modbus tcp %s, rtu %s, gpio %s, status page %s)\n",
              path.string().c_str(), c->model.path.string().c_str(), c->camera.source.c_str(),
              c->camera.options.width, c->camera.options.height, mode,
              c->modbus.tcp_enabled ? std::to_string(c->modbus.tcp.port).c_str() : "off",
              c->modbus.rtu.device.empty() ? "off" : c->modbus.rtu.device.c_str(),
              c->gpio.chip.empty() ? "off" : c->gpio.chip.c_str(), page.c_str());
  return 0;
}

}  // namespace dfgap::edge
