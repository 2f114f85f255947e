#include "app/edge/log.h"

#include <thread>

#include <gtest/gtest.h>

namespace dfgap::edge {
namespace {

TEST(RepeatLimiter, FirstLoggedThenOnePerIntervalWithTheCountHeldBack) {
  RepeatLimiter r(1);
  uint64_t held = 99;
  EXPECT_TRUE(r.should_log(Event::kCameraTimeout, held));
  EXPECT_EQ(held, 0u);
  for (int i = 0; i < 5; ++i) EXPECT_FALSE(r.should_log(Event::kCameraTimeout, held));
  EXPECT_TRUE(r.should_log(Event::kFrameFailed, held));  // events are limited apart
  std::this_thread::sleep_for(std::chrono::milliseconds(1050));
  EXPECT_TRUE(r.should_log(Event::kCameraTimeout, held));
  EXPECT_EQ(held, 5u);
}

TEST(RepeatLimiter, ZeroIntervalLogsEveryEvent) {
  RepeatLimiter r(0);
  uint64_t held = 0;
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(r.should_log(Event::kModelFailed, held));
}

TEST(Logging, LevelsAreChecked) {
  EXPECT_TRUE(setup_logging("debug").ok());
  EXPECT_TRUE(setup_logging("off").ok());
  EXPECT_FALSE(setup_logging("loud").ok());
}

}  // namespace
}  // namespace dfgap::edge
