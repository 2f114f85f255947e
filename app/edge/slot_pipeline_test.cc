#include "app/edge/slot_pipeline.h"

#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace dfgap::edge {
namespace {

using std::chrono::milliseconds;

TEST(SlotPipeline, LatestWinsTakesTheNewestAndDropsTheRest) {
  SlotPipeline p(4, true);
  const int a = p.acquire(), b = p.acquire(), c = p.acquire();
  p.put(a, Stage::kCaptured);
  p.put(b, Stage::kCaptured);
  p.put(c, Stage::kCaptured);
  EXPECT_EQ(p.take(Stage::kCaptured, milliseconds(10)), c);
  EXPECT_EQ(p.dropped(), 2u);
  EXPECT_EQ(p.take(Stage::kCaptured, milliseconds(10)), -1);  // a and b went back free, not to the model
}

TEST(SlotPipeline, LatestWinsCaptureNeverWaits) {
  SlotPipeline p(2, true);
  const int a = p.acquire();
  p.put(a, Stage::kCaptured);
  const int b = p.acquire();  // the last free slot
  const int c = p.acquire();  // none free: the oldest captured one (a) is taken back
  EXPECT_EQ(c, a);
  EXPECT_EQ(p.dropped(), 1u);
  p.put(b, Stage::kInferred);
  p.put(c, Stage::kCaptured);
  EXPECT_EQ(p.take(Stage::kCaptured, milliseconds(10)), c);
  // Every slot downstream of capture: the frame is dropped, acquire() does not block.
  EXPECT_EQ(p.acquire(), -1);
  EXPECT_EQ(p.dropped(), 2u);
}

TEST(SlotPipeline, EveryFrameKeepsOrderAndWaitsForAFreeSlot) {
  SlotPipeline p(2, false);
  std::vector<int> order;
  std::thread consumer([&] {
    for (;;) {
      const int s = p.take(Stage::kCaptured, milliseconds(1000));
      if (s < 0) break;
      order.push_back(s);
      std::this_thread::sleep_for(milliseconds(5));
      p.put(s, Stage::kFree);
    }
  });
  std::vector<int> produced;
  for (int i = 0; i < 10; ++i) {
    const int s = p.acquire();  // waits while both slots are with the consumer
    ASSERT_GE(s, 0);
    produced.push_back(s);
    p.put(s, Stage::kCaptured);
  }
  p.finish(Stage::kCaptured);
  consumer.join();
  EXPECT_EQ(order, produced);
  EXPECT_EQ(p.dropped(), 0u);
  EXPECT_TRUE(p.drained(Stage::kCaptured));
}

TEST(SlotPipeline, StopEndsCaptureButLetsInferredFramesOut) {
  SlotPipeline p(3, false);
  const int a = p.acquire();
  p.put(a, Stage::kInferred);
  const int b = p.acquire();
  p.put(b, Stage::kCaptured);
  p.stop();
  EXPECT_EQ(p.acquire(), -1);
  EXPECT_EQ(p.take(Stage::kCaptured, milliseconds(10)), -1);  // nothing new reaches the model
  EXPECT_TRUE(p.drained(Stage::kCaptured));
  EXPECT_EQ(p.take(Stage::kInferred, milliseconds(10)), a);  // the finished frame is still published
  p.finish(Stage::kInferred);
  EXPECT_TRUE(p.drained(Stage::kInferred));
}

TEST(SlotPipeline, TakeTimesOut) {
  SlotPipeline p(2, true);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(p.take(Stage::kCaptured, milliseconds(30)), -1);
  EXPECT_GE(std::chrono::steady_clock::now() - t0, milliseconds(25));
  EXPECT_FALSE(p.drained(Stage::kCaptured));
}

}  // namespace
}  // namespace dfgap::edge
