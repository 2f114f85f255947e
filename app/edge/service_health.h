#pragma once
// The service's health as the service manager sees it: ready once the first frame came or the
// camera is known lost (the model is loaded before the loop starts), then a keep-alive only while
// the loop's own threads make progress (service_notifier.h sends them): the capture thread back
// from the camera (a frame, a timeout or a loss), frames through the model while frames come (else
// the inference thread back from its waits; triggered: from each trigger wait or model run, while
// the trigger input lives), and the PLC interface's heartbeat advancing. The watchdog guards the
// loop, not the camera: a camera lost or silent is shown to the PLC (ERROR_CODE) and reopened in
// the process. A hung model, a capture thread stuck in a driver, a dead GPIO trigger input or a
// dead PLC interface stop the keep-alives, and the manager's watchdog restarts the service.
// Runs on the loop's publishing thread (LoopPassHook); allocates nothing.
#include <atomic>
#include <cstdint>
#include <functional>

#include "app/edge/loop.h"
#include "app/edge/service_notifier.h"
#include "hal/plc/plc_handshake.h"

namespace dfgap::edge {

struct HealthOptions {
  bool triggered = false;          // trigger.mode gpio or modbus: frames go through only when triggered
  // True once the trigger input is dead (the GPIO trigger thread ended on an error): from then
  // on empty trigger waits are no progress, since no trigger can come. Empty: it never fails.
  std::function<bool()> trigger_input_failed = nullptr;
  int64_t status_interval_ns = 10'000'000'000;  // STATUS lines without a watchdog
  int heartbeat_ms = 100;          // the PLC handshake's heartbeat period
};

class ServiceHealth {
 public:
  ServiceHealth(const ServiceNotifier& notifier, const plc::PlcHandshake& plc, const HealthOptions& options,
                const std::atomic<bool>& stop);

  void on_pass(const LoopProgress& progress, int64_t now_ns);

  // Keep-alives sent so far (tests, the final log line).
  uint64_t keepalives() const { return keepalives_; }

 private:
  // Empty when healthy, else why not (a static string).
  const char* stall_reason(const LoopProgress& p, uint16_t heartbeat) const;

  const ServiceNotifier& notifier_;
  const plc::PlcHandshake& plc_;
  const HealthOptions options_;
  const std::atomic<bool>& stop_;
  const int64_t interval_ns_;  // keep-alives (or status lines) this often
  bool ready_ = false, stopping_ = false;
  LoopProgress base_;          // at the last keep-alive
  uint16_t base_heartbeat_ = 0;
  int64_t base_ns_ = 0;
  int64_t last_status_ns_ = 0;
  std::atomic<uint64_t> keepalives_{0};
};

}  // namespace dfgap::edge
