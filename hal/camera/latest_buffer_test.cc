#include "hal/camera/latest_buffer.h"

#include <gtest/gtest.h>

#include <atomic>
#include <thread>

namespace dfgap::camera {
namespace {

using std::chrono::milliseconds;

TEST(LatestBuffer, NewestWinsAndTheDisplacedComeBack) {
  LatestBuffer b;
  int index = -1;
  EXPECT_EQ(b.take(milliseconds(1), index), LatestBuffer::Take::kTimeout);
  EXPECT_EQ(b.offer(0), -1);
  EXPECT_EQ(b.offer(1), 0);  // 0 goes back to the driver unseen
  EXPECT_EQ(b.offer(2), 1);
  ASSERT_EQ(b.take(milliseconds(1), index), LatestBuffer::Take::kReady);
  EXPECT_EQ(index, 2);
  EXPECT_EQ(b.take(milliseconds(1), index), LatestBuffer::Take::kTimeout);  // taken once only
}

TEST(LatestBuffer, FailureWakesTheLoopUntilReset) {
  LatestBuffer b;
  std::thread t([&] {
    std::this_thread::sleep_for(milliseconds(20));
    b.fail();
  });
  int index = -1;
  EXPECT_EQ(b.take(std::chrono::seconds(5), index), LatestBuffer::Take::kFailed);
  t.join();
  b.reset();
  EXPECT_EQ(b.take(milliseconds(1), index), LatestBuffer::Take::kTimeout);
}

// A writer far faster than the reader: every index is either taken or displaced exactly once.
TEST(LatestBuffer, EveryIndexAccountedForUnderContention) {
  LatestBuffer b;
  constexpr int kFrames = 20000;
  std::atomic<int> displaced{0};
  std::thread writer([&] {
    for (int i = 0; i < kFrames; ++i)
      if (b.offer(i) >= 0) ++displaced;
  });
  int taken = 0, last = -1, index = -1;
  while (true) {
    const auto r = b.take(milliseconds(200), index);
    if (r != LatestBuffer::Take::kReady) break;
    EXPECT_GT(index, last);  // never an older frame after a newer one
    last = index;
    ++taken;
  }
  writer.join();
  EXPECT_EQ(taken + displaced.load(), kFrames);
  EXPECT_EQ(last, kFrames - 1);
}

}  // namespace
}  // namespace dfgap::camera
