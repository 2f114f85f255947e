#include "hal/camera/reopening_source.h"

#include <algorithm>
#include <thread>

namespace dfgap::camera {

ReopeningSource::ReopeningSource(ReopeningConfig config, std::unique_ptr<FrameSource> first)
    : config_(std::move(config)), inner_(std::move(first)), backoff_(config_.reopen_first) {}

SourceStats ReopeningSource::stats() const {
  std::lock_guard lock(mutex_);
  SourceStats s = closed_;
  if (inner_) {
    const SourceStats i = inner_->stats();
    s.delivered += i.delivered;
    s.dropped += i.dropped;
    s.skipped += i.skipped;
    s.rejected += i.rejected;
    s.lost += i.lost;
    s.reopened += i.reopened;
  }
  return s;
}

std::string ReopeningSource::description() const {
  std::lock_guard lock(mutex_);
  if (inner_) return inner_->description();
  return last_description_.empty() ? config_.name + " (not there)" : last_description_;
}

Grab ReopeningSource::next(std::chrono::milliseconds timeout, Frame& frame) {
  if (!inner_) return reopen(timeout);
  const Grab g = inner_->next(timeout, frame);
  if (g != Grab::kLost) return g;
  // Closed now and opened afresh later: after a loss a device's state is not to be trusted.
  std::unique_ptr<FrameSource> gone;
  {
    std::lock_guard lock(mutex_);
    const SourceStats i = inner_->stats();
    closed_.delivered += i.delivered;
    closed_.dropped += i.dropped;
    closed_.skipped += i.skipped;
    closed_.rejected += i.rejected;
    closed_.lost += std::max<uint64_t>(i.lost, 1);
    closed_.reopened += i.reopened;
    last_description_ = inner_->description();
    gone = std::move(inner_);
  }
  gone.reset();
  loss_reported_ = true;  // the inner source has reported this one
  backoff_ = config_.reopen_first;
  next_attempt_ = std::chrono::steady_clock::now() + backoff_;
  return Grab::kLost;
}

Grab ReopeningSource::reopen(std::chrono::milliseconds timeout) {
  if (!loss_reported_) {  // missing from the start
    loss_reported_ = true;
    {
      std::lock_guard lock(mutex_);
      ++closed_.lost;
    }
    next_attempt_ = std::chrono::steady_clock::now();
    return Grab::kLost;
  }
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (std::chrono::steady_clock::now() >= next_attempt_) {
      auto opened = config_.open();
      if (opened) {
        config_.log(config_.name + ": open again: " + (*opened)->description());
        std::lock_guard lock(mutex_);
        inner_ = std::move(*opened);
        ++closed_.reopened;
        loss_reported_ = false;
        last_error_.clear();
        return Grab::kTimeout;  // frames from the next call on
      }
      // Said once per cause: the same refusal every back-off would flood the log.
      if (opened.error().message != last_error_) {
        last_error_ = opened.error().message;
        config_.log(config_.name + ": not open yet: " + last_error_);
      }
      backoff_ = std::min(backoff_ * 2, config_.reopen_max);
      next_attempt_ = std::chrono::steady_clock::now() + backoff_;
    }
    std::this_thread::sleep_until(std::min(deadline, next_attempt_));
  }
  return Grab::kTimeout;
}

}  // namespace dfgap::camera
