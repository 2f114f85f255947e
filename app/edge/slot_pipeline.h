#pragma once
// The bounded, preallocated hand-offs between the loop's threads: a fixed set of slots (indices
// into the caller's array of FrameResults) moving free -> captured -> inferred -> free, each
// stage owned by one thread at a time. Nothing allocates after construction (a mutex, a
// condition variable, fixed arrays).
//
// Two policies:
// - latest wins (the service): a taker gets the newest slot of a stage and the older ones go
//   back free, counted as dropped; a capture that finds no free slot takes back the oldest
//   captured one (dropped), so the camera never waits for the model.
// - every slot (replay): takers get the oldest slot, in order, and a producer waits for a free
//   slot: no frame is lost, results come out in input order.
#include <array>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>

namespace dfgap::edge {

enum class Stage : uint8_t { kFree, kCapturing, kCaptured, kInferring, kInferred, kPublishing };

class SlotPipeline {
 public:
  static constexpr int kMaxSlots = 8;
  SlotPipeline(int slots, bool latest_wins);

  // A free slot for the capture thread, in kCapturing; -1 once stopped (or, latest wins, when
  // every slot is held downstream: the frame is dropped).
  int acquire();
  // Moves a slot the caller holds to the next ready stage (kCaptured or kInferred) or back free.
  void put(int slot, Stage to);
  // A slot of `from` (kCaptured or kInferred), moved to the stage after it; -1 at the timeout,
  // once stopped, or once `from`'s producer has finished and nothing of it is left.
  int take(Stage from, std::chrono::milliseconds timeout);
  // The producer of `stage` (kCaptured: capture; kInferred: inference) will put no more.
  void finish(Stage stage);
  // finish(stage) was called and no slot is left in it: the taker is done.
  bool drained(Stage stage) const;
  // No frame enters or reaches the model after this: acquire() and take(kCaptured) return -1
  // (waits wake); what is already inferred can still be taken until drained.
  void stop();
  bool stopped() const;

  uint64_t dropped() const;  // slots passed over by the latest-wins policy

 private:
  int oldest_locked(Stage s) const;
  int newest_locked(Stage s) const;

  const int slots_;
  const bool latest_;
  mutable std::mutex mu_;
  std::condition_variable changed_;
  std::array<Stage, kMaxSlots> stage_{};
  std::array<uint64_t, kMaxSlots> order_{};  // when the slot entered its stage
  uint64_t next_order_ = 1;
  bool finished_captured_ = false, finished_inferred_ = false, stopped_ = false;
  uint64_t dropped_ = 0;
};

}  // namespace dfgap::edge
