#pragma once
// The loop's side of the status page (status_server.h): on the publishing thread, each published
// frame is copied into a preallocated triple buffer (common/latest_slot.h) with its register
// records, its stage times go into the histograms, and every pass updates the counters. The
// page's threads take the newest frame and read the counters without ever holding up the loop.
// Nothing the loop calls here allocates (loop_no_allocation_test.cc runs with a page attached).
#include <atomic>
#include <cstdint>

#include "app/edge/frame_result.h"
#include "app/edge/loop.h"
#include "app/edge/stage_histograms.h"
#include "common/latest_slot.h"
#include "hal/plc/register_map.h"

namespace dfgap::edge {

struct StatusFrame {
  FrameResult frame;            // its rgb and masks [0, count)
  plc::ResultSnapshot result;   // the register records published for it: poses and grasp targets
  int64_t latency_ns = 0;       // capture (or read) to published
  int64_t t_published_ns = 0;   // CLOCK_MONOTONIC
  uint64_t ordinal = 0;         // 1 for the first frame the feed saw, then +1 per frame
};

// Totals over every loop the feed has seen (replay runs one loop per input).
struct StatusCounters {
  uint64_t captured = 0, processed = 0, published = 0, dropped = 0, failed = 0, parts = 0, triggers = 0,
           trigger_timeouts = 0;
  bool camera_lost = false;
  bool ended = false;             // every input done (replay), the page still up
  int64_t last_frame_ns = 0;      // CLOCK_MONOTONIC of the last published frame; 0: none yet
};

class StatusFeed {
 public:
  // The frame size and part count the loop's FrameResults have.
  StatusFeed(int width, int height, int max_parts);

  // Publishing thread (the loop's sink): after the PLC has r; published is the publisher's last().
  void on_frame(const FrameResult& r, const plc::ResultSnapshot& published, int64_t now_ns);
  // Publishing thread (the loop's pass hook).
  void on_pass(const LoopProgress& p);
  // Between loops: the next loop counts from zero again, added to what the earlier ones did.
  void next_loop();
  void set_ended() { ended_ = true; }

  // Page's threads: the newest frame not yet taken, or nullptr (one reader: the renderer).
  const StatusFrame* take_frame() { return frames_.take(); }
  StatusCounters counters() const;
  std::array<HistogramCounts, kTimedStages> histograms() const { return histograms_.read(); }

 private:
  struct Totals {
    std::atomic<uint64_t> captured{0}, processed{0}, published{0}, dropped{0}, failed{0}, parts{0}, triggers{0},
        trigger_timeouts{0};
  };
  LatestSlot<StatusFrame> frames_;
  StageHistograms histograms_;
  Totals current_, earlier_;  // this loop's latest progress; the finished loops' sums
  std::atomic<bool> camera_lost_{false}, ended_{false};
  std::atomic<int64_t> last_frame_ns_{0};
  uint64_t ordinal_ = 0;      // publishing thread's
};

// to = from's frame without allocating: to must be sized for from (make_frame_result with the
// same size and at least from.count parts). Only the masks [0, count) are copied.
void copy_frame(const FrameResult& from, FrameResult& to);

}  // namespace dfgap::edge
