#pragma once
// The PLC handshake's discrete half: a trigger input and ready / busy / result-valid / error
// outputs on GPIO lines, wired to the register image's handshake (docs/modbus.md, "GPIO").
// Two threads: one turns debounced trigger edges into triggers, one drives the outputs from the
// handshake's status (result-valid as a level or as a pulse per new result).
#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include "common/result.h"
#include "hal/gpio/gpio_lines.h"
#include "hal/plc/plc_handshake.h"

namespace dfgap::gpio {

enum class TriggerEdge { kRising, kFalling, kBoth };  // of the logical level (after active_low)
Result<TriggerEdge> trigger_edge_from_name(const std::string& name);  // rising, falling, both

struct PlcGpioConfig {
  std::string chip;                // e.g. gpiochip0 or a chip label
  std::string consumer = "dfgap";  // shown by gpioinfo
  LineConfig trigger;              // empty name: no trigger input
  TriggerEdge trigger_edge = TriggerEdge::kRising;
  Bias trigger_bias = Bias::kAsIs;
  int debounce_ms = 5;             // the level must hold this long; 0: every edge counts
  LineConfig ready, busy, result_valid, error;  // empty names: not driven
  int result_valid_pulse_ms = 0;   // 0: level (follows RESULT_VALID); > 0: a pulse per new result
  // Where the trigger thread reports the error it ends on (once); empty: stderr.
  std::function<void(const std::string& line)> log;
};

struct PlcGpioStats {
  uint64_t edges = 0;      // raw edges seen on the trigger line
  uint64_t triggers = 0;   // debounced activations handed to the handshake
  uint64_t accepted = 0;
  uint64_t missed = 0;
  uint64_t pulses = 0;
};

class PlcGpio {
 public:
  static Result<std::unique_ptr<PlcGpio>> start(const PlcGpioConfig& config, plc::PlcHandshake& plc);
  ~PlcGpio();  // stops both threads; outputs go to inactive before the lines are released
  PlcGpio(const PlcGpio&) = delete;
  PlcGpio& operator=(const PlcGpio&) = delete;
  PlcGpioStats stats() const;
  // The trigger thread ended on a poll, read or level error: logged, ERROR_CODE 6 set, and no
  // GPIO trigger is seen until the service restarts.
  bool trigger_failed() const { return trigger_failed_; }

 private:
  PlcGpio(const PlcGpioConfig& config, plc::PlcHandshake& plc, int stop_fd);
  void trigger_loop();
  void output_loop();
  void set(std::unique_ptr<OutputLine>& line, bool active);
  void fail_trigger(const std::string& why);

  const PlcGpioConfig config_;
  plc::PlcHandshake& plc_;
  const int stop_fd_;
  std::unique_ptr<InputLine> trigger_;
  std::unique_ptr<OutputLine> ready_, busy_, result_valid_, error_;
  std::atomic<bool> stop_{false}, trigger_failed_{false};
  std::atomic<uint64_t> edges_{0}, triggers_{0}, accepted_{0}, missed_{0}, pulses_{0};
  std::thread trigger_thread_, output_thread_;
};

}  // namespace dfgap::gpio
