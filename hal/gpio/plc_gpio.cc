#include "hal/gpio/plc_gpio.h"

#include <poll.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <cerrno>
#include <algorithm>
#include <cstdio>
#include <cstring>

namespace dfgap::gpio {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

Result<TriggerEdge> trigger_edge_from_name(const std::string& name) {
  if (name == "rising") return TriggerEdge::kRising;
  if (name == "falling") return TriggerEdge::kFalling;
  if (name == "both") return TriggerEdge::kBoth;
  return Error{"trigger edge '" + name + "': expected rising, falling or both"};
}

Result<std::unique_ptr<PlcGpio>> PlcGpio::start(const PlcGpioConfig& config, plc::PlcHandshake& plc) {
  if (config.chip.empty()) return Error{"gpio: no chip given"};
  if (config.debounce_ms < 0 || config.debounce_ms > 10000) return Error{"gpio debounce_ms: 0..10000"};
  if (config.result_valid_pulse_ms < 0 || config.result_valid_pulse_ms > 60000)
    return Error{"gpio result_valid_pulse_ms: 0..60000"};
  const int stop = eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
  if (stop < 0) return Error{std::string("eventfd: ") + std::strerror(errno)};
  std::unique_ptr<PlcGpio> g(new PlcGpio(config, plc, stop));
  // Every line is requested before any thread runs: a wrong name is a setup error.
  if (!config.trigger.name.empty()) {
    auto in = InputLine::open(config.chip, config.trigger, config.trigger_bias, config.consumer);
    if (!in) return in.error();
    g->trigger_ = std::move(*in);
  }
  const plc::StatusView s = plc.status();
  const struct {
    const LineConfig& line;
    std::unique_ptr<OutputLine>& out;
    bool initial;
  } outputs[] = {
      {config.ready, g->ready_, (s.status & plc::kStReady) != 0},
      {config.busy, g->busy_, (s.status & plc::kStBusy) != 0},
      {config.result_valid, g->result_valid_,
       config.result_valid_pulse_ms == 0 && (s.status & plc::kStResultValid) != 0},
      {config.error, g->error_, (s.status & plc::kStError) != 0},
  };
  for (const auto& o : outputs) {
    if (o.line.name.empty()) continue;
    auto out = OutputLine::open(config.chip, o.line, o.initial, config.consumer);
    if (!out) return out.error();
    o.out = std::move(*out);
  }
  if (g->trigger_) g->trigger_thread_ = std::thread([p = g.get()] { p->trigger_loop(); });
  g->output_thread_ = std::thread([p = g.get()] { p->output_loop(); });
  return g;
}

PlcGpio::PlcGpio(const PlcGpioConfig& config, plc::PlcHandshake& plc, int stop_fd)
    : config_(config), plc_(plc), stop_fd_(stop_fd) {}

PlcGpio::~PlcGpio() {
  stop_ = true;
  const uint64_t one = 1;
  [[maybe_unused]] ssize_t n = write(stop_fd_, &one, sizeof one);
  if (trigger_thread_.joinable()) trigger_thread_.join();
  if (output_thread_.joinable()) output_thread_.join();
  for (auto* line : {&ready_, &busy_, &result_valid_, &error_}) set(*line, false);
  close(stop_fd_);
}

PlcGpioStats PlcGpio::stats() const { return {edges_, triggers_, accepted_, missed_, pulses_}; }

void PlcGpio::set(std::unique_ptr<OutputLine>& line, bool active) {
  if (line) (void)line->set(active);  // a failing set is retried by the next status change
}

// Once per service: the thread ends after it, and only a restart brings the line back.
void PlcGpio::fail_trigger(const std::string& why) {
  if (stop_ || trigger_failed_.exchange(true)) return;
  plc_.set_error(plc::ErrorCode::kTriggerInput);
  const std::string line = "gpio: trigger line '" + config_.trigger.name + "' on " + config_.chip + ": " + why +
                           "; GPIO triggers are no longer seen (error 6)";
  if (config_.log) config_.log(line);
  else std::fprintf(stderr, "%s\n", line.c_str());
}

// Linux 6.1 does not wake a poll already waiting on a line when its chip is removed; a new poll
// sees POLLERR at once, so the wait is cut into slices this long.
constexpr int kChipCheckMs = 1000;

void PlcGpio::trigger_loop() {
  auto level = trigger_->value();
  bool stable = level.ok() && *level;  // the debounced logical level
  const auto activates = [&](bool rising) {
    switch (config_.trigger_edge) {
      case TriggerEdge::kRising: return rising;
      case TriggerEdge::kFalling: return !rising;
      case TriggerEdge::kBoth: return true;
    }
    return false;
  };
  const auto fire = [&] {
    ++triggers_;
    const plc::TriggerOutcome o = plc_.request_trigger(plc::TriggerSource::kGpio);
    if (o.accepted) ++accepted_;
    if (o.missed) ++missed_;
  };
  const auto errno_text = [](const char* what) { return std::string(what) + ": " + std::strerror(errno); };
  while (!stop_) {
    pollfd p[2] = {{trigger_->fd(), POLLIN, 0}, {stop_fd_, POLLIN, 0}};
    if (poll(p, 2, kChipCheckMs) < 0 && errno != EINTR) return fail_trigger(errno_text("poll"));
    if (p[1].revents) return;
    if (!(p[0].revents & POLLIN)) {
      if (p[0].revents & (POLLERR | POLLHUP | POLLNVAL)) return fail_trigger("the chip went away (poll error)");
      continue;
    }
    auto edge = trigger_->read_edge();
    if (!edge) return fail_trigger(edge.error().message);
    ++edges_;
    if (config_.debounce_ms == 0) {
      stable = edge->rising;
      if (activates(edge->rising)) fire();
      continue;
    }
    // Debounce: wait until the line has been quiet for debounce_ms, then take its level.
    for (;;) {
      pollfd q[2] = {{trigger_->fd(), POLLIN, 0}, {stop_fd_, POLLIN, 0}};
      const int r = poll(q, 2, config_.debounce_ms);
      if (r < 0 && errno != EINTR) return fail_trigger(errno_text("poll"));
      if (q[1].revents) return;
      if (r == 0) break;
      if (!(q[0].revents & POLLIN) && (q[0].revents & (POLLERR | POLLHUP | POLLNVAL)))
        return fail_trigger("the chip went away (poll error)");
      if (q[0].revents & POLLIN) {
        if (auto e = trigger_->read_edge(); !e) return fail_trigger(e.error().message);
        ++edges_;
      }
    }
    level = trigger_->value();
    if (!level) return fail_trigger(level.error().message);
    if (*level != stable) {
      stable = *level;
      if (activates(stable)) fire();
    }
  }
}

void PlcGpio::output_loop() {
  plc::StatusView s = plc_.status();
  uint32_t pulsed_result = s.result_id;
  bool pulsing = false;
  Clock::time_point pulse_end{};
  uint64_t applied_seq = ~uint64_t{0};
  while (!stop_) {
    if (s.seq != applied_seq) {
      applied_seq = s.seq;
      set(ready_, s.status & plc::kStReady);
      set(busy_, s.status & plc::kStBusy);
      set(error_, s.status & plc::kStError);
      if (config_.result_valid_pulse_ms == 0) {
        set(result_valid_, s.status & plc::kStResultValid);
      } else if (s.result_id != pulsed_result) {  // a new result: one pulse, whatever the handshake does
        pulsed_result = s.result_id;
        set(result_valid_, true);
        ++pulses_;
        pulsing = true;
        pulse_end = Clock::now() + milliseconds(config_.result_valid_pulse_ms);
      }
    }
    auto wait = milliseconds(200);  // bounded, so stop is noticed
    if (pulsing) {
      const auto left = std::chrono::duration_cast<milliseconds>(pulse_end - Clock::now());
      if (left.count() <= 0) {
        set(result_valid_, false);
        pulsing = false;
      } else {
        wait = std::min(wait, left);
      }
    }
    s = plc_.wait_status_change(s.seq, wait);
  }
}

}  // namespace dfgap::gpio
