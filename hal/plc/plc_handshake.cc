#include "hal/plc/plc_handshake.h"

#include <poll.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <string>

namespace dfgap::plc {

Result<std::unique_ptr<PlcHandshake>> PlcHandshake::create(const RegisterMapConfig& map,
                                                           const HandshakeConfig& handshake) {
  if (Status s = validate(map); !s) return with_context("register map", s.error());
  if (handshake.heartbeat_ms < 10 || handshake.heartbeat_ms > 60000)
    return Error{"heartbeat_ms " + std::to_string(handshake.heartbeat_ms) + ": expected 10..60000"};
  const int fd = eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
  if (fd < 0) return Error{std::string("eventfd: ") + std::strerror(errno)};
  return std::unique_ptr<PlcHandshake>(new PlcHandshake(map, handshake, fd));
}

PlcHandshake::PlcHandshake(const RegisterMapConfig& map, const HandshakeConfig& handshake, int wake_fd)
    : map_(map), config_(handshake), wake_fd_(wake_fd), scratch_(map_.size()), image_(map_.size()) {
  map_.encode_constants(image_);
  map_.encode_result(ResultSnapshot{}, 0, 0, image_);  // result id 0: no result yet
  control_ = handshake.trigger_enabled_at_start ? kCtlTriggerEnable : 0;
  image_[reg::kControl] = control_;
  refresh_status_locked();
  publisher_ = std::thread([this] { publisher_loop(); });
}

PlcHandshake::~PlcHandshake() {
  {
    std::lock_guard lock(mu_);
    stop_ = true;
  }
  changed_.notify_all();
  wake_publisher();
  publisher_.join();
  close(wake_fd_);
}

void PlcHandshake::wake_publisher() {
  const uint64_t one = 1;
  [[maybe_unused]] ssize_t n = ::write(wake_fd_, &one, sizeof one);  // EAGAIN: already awake
}

uint8_t PlcHandshake::read(uint16_t address, uint16_t count, uint16_t* out) const {
  if (size_t(address) + count > image_.size()) return 2;
  std::lock_guard lock(mu_);
  std::copy_n(image_.begin() + address, count, out);
  return 0;
}

uint8_t PlcHandshake::write(uint16_t address, uint16_t count, const uint16_t* values) {
  if (address >= reg::kControlEnd || size_t(address) + count > reg::kControlEnd) return 2;
  for (uint16_t k = 0; k < count; ++k) {
    const uint16_t a = static_cast<uint16_t>(address + k), v = values[k];
    if (a == reg::kControl && (v & ~kCtlDefined)) return 3;
    if (a == reg::kClassFilter && (v >> kNumClasses)) return 3;
  }
  bool acknowledged = false;
  {
    std::lock_guard lock(mu_);
    const bool was_valid = result_valid_;
    for (uint16_t k = 0; k < count; ++k) {
      const uint16_t a = static_cast<uint16_t>(address + k);
      if (a == reg::kClassFilter) image_[a] = values[k];
      if (a == reg::kControl) apply_control_locked(values[k]);
    }
    acknowledged = was_valid && !result_valid_;
    refresh_status_locked();
  }
  if (acknowledged) wake_publisher();  // a result waiting behind the latch may go out now
  return 0;
}

void PlcHandshake::apply_control_locked(uint16_t value) {
  const uint16_t rising = value & ~control_, falling = control_ & ~value;
  control_ = value;
  image_[reg::kControl] = value;
  if (rising & kCtlClearError) {
    error_ = 0;
    missed_ = false;
  }
  if (rising & kCtlTrigger) accept_trigger_locked(TriggerSource::kModbus);
  if ((falling & kCtlTrigger) && trigger_source_ == TriggerSource::kModbus) trigger_ack_ = false;
  if (rising & kCtlResultAck) result_valid_ = false;
}

TriggerOutcome PlcHandshake::accept_trigger_locked(TriggerSource source) {
  if (!(control_ & kCtlTriggerEnable)) return {};
  const bool ready = online_ && !busy_ && !(config_.latch_results && result_valid_) && error_ == 0;
  if (!ready) {
    missed_ = true;
    ++missed_count_;
    return {false, true, 0};
  }
  current_trigger_ = ++trigger_id_;
  busy_ = true;
  trigger_ack_ = true;
  trigger_source_ = source;
  trigger_pending_ = true;
  return {true, false, current_trigger_};
}

void PlcHandshake::refresh_status_locked() {
  const bool enabled = control_ & kCtlTriggerEnable;
  const bool ready =
      online_ && enabled && !busy_ && !(config_.latch_results && result_valid_) && error_ == 0;
  uint16_t st = 0;
  if (ready) st |= kStReady;
  if (busy_) st |= kStBusy;
  if (trigger_ack_) st |= kStTriggerAck;
  if (result_valid_) st |= kStResultValid;
  if (missed_) st |= kStMissedTrigger;
  if (error_) st |= kStError;
  if (enabled) st |= kStTriggerEnabled;
  if (online_) st |= kStOnline;
  const StatusView before = view_locked();
  image_[reg::kStatus] = st;
  image_[reg::kErrorCode] = error_;
  map_.put_u32(image_, reg::kTriggerId, trigger_id_);
  map_.put_u32(image_, reg::kMissedTriggers, missed_count_);
  map_.put_u32(image_, reg::kResultsReplaced, slot_.replaced());
  const StatusView after = view_locked();
  if (after.status != before.status || after.error_code != before.error_code ||
      after.trigger_id != before.trigger_id || after.result_id != before.result_id || seq_ == 0) {
    ++seq_;
  }
  changed_.notify_all();
}

StatusView PlcHandshake::view_locked() const {
  return {seq_, image_[reg::kStatus], image_[reg::kErrorCode], trigger_id_, result_id_};
}

void PlcHandshake::publish(const ResultSnapshot& snapshot) {
  {
    std::lock_guard lock(publish_mu_);  // one writer at a time; never held by a server
    slot_.put(snapshot);
  }
  wake_publisher();
}

std::optional<uint32_t> PlcHandshake::wait_trigger(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mu_);
  if (!changed_.wait_for(lock, timeout, [&] { return trigger_pending_ || stop_; })) return std::nullopt;
  if (!trigger_pending_) return std::nullopt;
  trigger_pending_ = false;
  return current_trigger_;
}

void PlcHandshake::abort_trigger(ErrorCode why) {
  std::lock_guard lock(mu_);
  busy_ = false;
  if (trigger_source_ != TriggerSource::kModbus) trigger_ack_ = false;
  trigger_pending_ = false;
  error_ = static_cast<uint16_t>(why);
  refresh_status_locked();
}

void PlcHandshake::set_online(bool online) {
  std::lock_guard lock(mu_);
  online_ = online && !safe_;  // go_safe() is final: a camera coming back late does not undo it
  refresh_status_locked();
}

void PlcHandshake::set_diagnostics(const LoopDiagnostics& d) {
  const auto unit = [](double us) {
    return static_cast<uint16_t>(std::clamp(std::lround(us / kStageTimeUnitUs), 0l, 65535l));
  };
  std::lock_guard lock(mu_);
  map_.put_u32(image_, reg::kFramesProcessed, d.frames);
  map_.put_u32(image_, reg::kFramesDropped, d.dropped);
  image_[reg::kCaptureTime] = unit(d.capture_us);
  image_[reg::kPreprocessTime] = unit(d.preprocess_us);
  image_[reg::kSegmentationTime] = unit(d.segmentation_us);
  image_[reg::kPoseTime] = unit(d.pose_us);
  image_[reg::kPublishTime] = unit(d.publish_us);
}

void PlcHandshake::go_safe() {
  std::lock_guard lock(mu_);
  safe_ = true;
  online_ = false;
  busy_ = false;
  trigger_ack_ = false;
  trigger_pending_ = false;
  result_valid_ = false;
  refresh_status_locked();
  changed_.notify_all();
}

void PlcHandshake::set_error(ErrorCode code) {
  std::lock_guard lock(mu_);
  error_ = static_cast<uint16_t>(code);
  refresh_status_locked();
}

TriggerOutcome PlcHandshake::request_trigger(TriggerSource source) {
  std::lock_guard lock(mu_);
  const TriggerOutcome outcome = accept_trigger_locked(source);
  refresh_status_locked();
  return outcome;
}

StatusView PlcHandshake::status() const {
  std::lock_guard lock(mu_);
  return view_locked();
}

StatusView PlcHandshake::wait_status_change(uint64_t seen_seq, std::chrono::milliseconds timeout) const {
  std::unique_lock lock(mu_);
  changed_.wait_for(lock, timeout, [&] { return seq_ != seen_seq || stop_; });
  return view_locked();
}

void PlcHandshake::publisher_loop() {
  using Clock = std::chrono::steady_clock;
  const auto period = std::chrono::milliseconds(config_.heartbeat_ms);
  auto next_beat = Clock::now() + period;
  for (;;) {
    const auto wait = std::chrono::duration_cast<std::chrono::milliseconds>(next_beat - Clock::now());
    pollfd p{wake_fd_, POLLIN, 0};
    poll(&p, 1, static_cast<int>(std::max<int64_t>(0, wait.count()) + 1));
    uint64_t drained;
    [[maybe_unused]] ssize_t n = ::read(wake_fd_, &drained, sizeof drained);

    bool may_take;
    uint16_t filter;
    uint32_t next_id;
    {
      std::lock_guard lock(mu_);
      if (stop_) return;
      const auto now = Clock::now();
      if (now >= next_beat) {
        ++image_[reg::kHeartbeat];
        next_beat = (now - next_beat > period) ? now + period : next_beat + period;
      }
      may_take = !safe_ && !(config_.latch_results && result_valid_);
      filter = image_[reg::kClassFilter];
      next_id = result_id_ + 1;
    }
    if (!may_take) continue;
    const ResultSnapshot* s = slot_.take();
    if (!s) continue;
    // Encode outside the lock; servers only wait for the copy below.
    map_.encode_result(*s, next_id, filter, scratch_);
    std::lock_guard lock(mu_);
    if (safe_) continue;  // go_safe() came while encoding
    std::copy(scratch_.begin() + RegisterMap::result_begin(), scratch_.end(),
              image_.begin() + RegisterMap::result_begin());
    result_id_ = next_id;
    result_valid_ = true;
    if (busy_ && s->trigger_id != 0 && s->trigger_id == current_trigger_) {
      busy_ = false;
      if (trigger_source_ != TriggerSource::kModbus) trigger_ack_ = false;
    }
    refresh_status_locked();
  }
}

}  // namespace dfgap::plc
