#include "app/edge/slot_pipeline.h"

#include <algorithm>

namespace dfgap::edge {

SlotPipeline::SlotPipeline(int slots, bool latest_wins) : slots_(std::clamp(slots, 1, kMaxSlots)), latest_(latest_wins) {}

int SlotPipeline::oldest_locked(Stage s) const {
  int best = -1;
  for (int i = 0; i < slots_; ++i)
    if (stage_[size_t(i)] == s && (best < 0 || order_[size_t(i)] < order_[size_t(best)])) best = i;
  return best;
}

int SlotPipeline::newest_locked(Stage s) const {
  int best = -1;
  for (int i = 0; i < slots_; ++i)
    if (stage_[size_t(i)] == s && (best < 0 || order_[size_t(i)] > order_[size_t(best)])) best = i;
  return best;
}

int SlotPipeline::acquire() {
  std::unique_lock lock(mu_);
  for (;;) {
    if (stopped_) return -1;
    int slot = oldest_locked(Stage::kFree);
    if (slot < 0 && latest_) {
      slot = oldest_locked(Stage::kCaptured);
      if (slot >= 0) ++dropped_;
      else {
        ++dropped_;
        return -1;
      }
    }
    if (slot >= 0) {
      stage_[size_t(slot)] = Stage::kCapturing;
      order_[size_t(slot)] = next_order_++;
      return slot;
    }
    changed_.wait(lock);
  }
}

void SlotPipeline::put(int slot, Stage to) {
  {
    std::lock_guard lock(mu_);
    stage_[size_t(slot)] = to;
    order_[size_t(slot)] = next_order_++;
  }
  changed_.notify_all();
}

int SlotPipeline::take(Stage from, std::chrono::milliseconds timeout) {
  const Stage to = from == Stage::kCaptured ? Stage::kInferring : Stage::kPublishing;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  std::unique_lock lock(mu_);
  for (;;) {
    if (stopped_ && from == Stage::kCaptured) return -1;
    const int slot = latest_ ? newest_locked(from) : oldest_locked(from);
    if (slot >= 0) {
      if (latest_)
        for (int i = 0; i < slots_; ++i)
          if (i != slot && stage_[size_t(i)] == from) {
            stage_[size_t(i)] = Stage::kFree;
            ++dropped_;
          }
      stage_[size_t(slot)] = to;
      lock.unlock();
      changed_.notify_all();
      return slot;
    }
    const bool finished = from == Stage::kCaptured ? finished_captured_ : finished_inferred_;
    if (finished) return -1;
    if (changed_.wait_until(lock, deadline) == std::cv_status::timeout) return -1;
  }
}

void SlotPipeline::finish(Stage stage) {
  {
    std::lock_guard lock(mu_);
    if (stage == Stage::kCaptured) finished_captured_ = true;
    if (stage == Stage::kInferred) finished_inferred_ = true;
  }
  changed_.notify_all();
}

bool SlotPipeline::drained(Stage stage) const {
  std::lock_guard lock(mu_);
  if (stopped_ && stage == Stage::kCaptured) return true;
  const bool finished = stage == Stage::kCaptured ? finished_captured_ : finished_inferred_;
  return finished && oldest_locked(stage) < 0;
}

void SlotPipeline::stop() {
  {
    std::lock_guard lock(mu_);
    stopped_ = true;
  }
  changed_.notify_all();
}

bool SlotPipeline::stopped() const {
  std::lock_guard lock(mu_);
  return stopped_;
}

uint64_t SlotPipeline::dropped() const {
  std::lock_guard lock(mu_);
  return dropped_;
}

}  // namespace dfgap::edge
