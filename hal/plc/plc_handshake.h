#pragma once
// The register image and the handshake that runs on it (docs/modbus.md, "Handshake"): the one
// object the Modbus servers, the GPIO lines and the loop share. Thread-safe.
//
// - Servers read and write words (read(), write()); a write to the control word is where the
//   PLC's trigger, acknowledge and clear-error edges come in.
// - The loop waits for triggers (wait_trigger()) and hands over results (publish()): a copy into
//   a single-slot latest-wins buffer, which never waits for a server and never allocates.
// - A publisher thread moves the newest result into the image when the handshake allows it
//   (results are latched until acknowledged when so configured) and ticks the heartbeat.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "common/result.h"
#include "common/latest_slot.h"
#include "hal/plc/register_map.h"

namespace dfgap::plc {

struct HandshakeConfig {
  bool latch_results = true;   // a valid result stays until RESULT_ACK; newer ones wait (latest wins)
  bool trigger_enabled_at_start = false;  // TRIGGER_ENABLE's value before any PLC writes it
  int heartbeat_ms = 100;      // reg::kHeartbeat period
};

enum class TriggerSource { kModbus, kGpio, kSoftware };

struct TriggerOutcome {
  bool accepted = false;
  bool missed = false;  // refused because not ready (counted); neither: triggers are disabled
  uint32_t trigger_id = 0;
};

// What GPIO outputs and tests follow; seq changes whenever anything here does.
struct StatusView {
  uint64_t seq = 0;
  uint16_t status = 0;
  uint16_t error_code = 0;
  uint32_t trigger_id = 0;
  uint32_t result_id = 0;
};

class PlcHandshake {
 public:
  static Result<std::unique_ptr<PlcHandshake>> create(const RegisterMapConfig& map,
                                                      const HandshakeConfig& handshake);
  ~PlcHandshake();
  PlcHandshake(const PlcHandshake&) = delete;
  PlcHandshake& operator=(const PlcHandshake&) = delete;

  const RegisterMap& map() const { return map_; }
  size_t size() const { return map_.size(); }

  // Servers. Both return a Modbus exception code (0 = done): 2 for an address outside the image
  // or, for writes, outside the control block; 3 for a reserved bit or class set.
  uint8_t read(uint16_t address, uint16_t count, uint16_t* out) const;
  uint8_t write(uint16_t address, uint16_t count, const uint16_t* values);

  // The loop.
  void publish(const ResultSnapshot& snapshot);
  std::optional<uint32_t> wait_trigger(std::chrono::milliseconds timeout);
  void abort_trigger(ErrorCode why);  // the accepted trigger will get no result
  void set_online(bool online);  // after go_safe(): stays offline
  void set_error(ErrorCode code);
  // The diagnostics block (reg::kFramesProcessed ..). Never waits for the publisher.
  void set_diagnostics(const LoopDiagnostics& d);
  // The service is stopping: not online (READY low), not busy, no valid result (RESULT_VALID low),
  // and no later publish() reaches the image. GPIO outputs follow; final.
  void go_safe();

  // A trigger from outside Modbus (GPIO input, software); same rules as the control bit.
  TriggerOutcome request_trigger(TriggerSource source);

  StatusView status() const;
  // Returns as soon as status().seq != seen_seq, or at the timeout.
  StatusView wait_status_change(uint64_t seen_seq, std::chrono::milliseconds timeout) const;

 private:
  PlcHandshake(const RegisterMapConfig& map, const HandshakeConfig& handshake, int wake_fd);
  void publisher_loop();
  void wake_publisher();
  // Under mu_.
  TriggerOutcome accept_trigger_locked(TriggerSource source);
  void apply_control_locked(uint16_t value);
  void refresh_status_locked();
  StatusView view_locked() const;

  const RegisterMap map_;
  const HandshakeConfig config_;
  const int wake_fd_;  // eventfd: a new snapshot, an acknowledge, or stop

  std::mutex publish_mu_;  // publish() callers; the slot has one writer
  LatestSlot<ResultSnapshot> slot_;
  std::vector<uint16_t> scratch_;  // publisher's encoding buffer, pre-sized

  mutable std::mutex mu_;
  mutable std::condition_variable changed_;  // status seq, pending trigger
  std::vector<uint16_t> image_;
  uint16_t control_ = 0;
  bool online_ = false;
  bool busy_ = false;
  bool trigger_ack_ = false;
  TriggerSource trigger_source_ = TriggerSource::kModbus;
  bool result_valid_ = false;
  bool missed_ = false;
  uint16_t error_ = 0;
  uint32_t trigger_id_ = 0;
  uint32_t current_trigger_ = 0;   // being processed
  bool trigger_pending_ = false;   // accepted, not yet taken by wait_trigger
  uint32_t missed_count_ = 0;
  uint32_t result_id_ = 0;
  uint64_t seq_ = 0;
  bool stop_ = false;
  bool safe_ = false;  // go_safe() was called

  std::thread publisher_;
};

}  // namespace dfgap::plc
