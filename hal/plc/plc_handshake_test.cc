#include "hal/plc/plc_handshake.h"

#include <chrono>
#include <thread>

#include <gtest/gtest.h>

namespace dfgap::plc {
namespace {

using std::chrono::milliseconds;

std::unique_ptr<PlcHandshake> make(bool latch = true, bool enabled = false, int max_parts = 4) {
  auto p = PlcHandshake::create({max_parts, WordOrder::kABCD}, {latch, enabled, 20});
  EXPECT_TRUE(p.ok()) << p.error().message;
  return std::move(*p);
}

uint16_t word(const PlcHandshake& p, uint16_t address) {
  uint16_t w = 0;
  EXPECT_EQ(p.read(address, 1, &w), 0);
  return w;
}
uint32_t u32(const PlcHandshake& p, uint16_t address) {
  uint16_t w[2];
  EXPECT_EQ(p.read(address, 2, w), 0);
  return uint32_t{w[0]} << 16 | w[1];
}
void control(PlcHandshake& p, uint16_t v) { ASSERT_EQ(p.write(reg::kControl, 1, &v), 0); }

// Waits (bounded) until the status word has all of `set` and none of `clear`.
uint16_t await(const PlcHandshake& p, uint16_t set, uint16_t clear = 0) {
  StatusView s = p.status();
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (((s.status & set) != set || (s.status & clear)) && std::chrono::steady_clock::now() < deadline)
    s = p.wait_status_change(s.seq, milliseconds(100));
  return s.status;
}

ResultSnapshot result(uint32_t trigger_id, int parts) {
  ResultSnapshot s;
  s.trigger_id = trigger_id;
  s.count = static_cast<uint16_t>(parts);
  s.parts_detected = s.count;
  for (int i = 0; i < parts; ++i) s.parts[size_t(i)].part_class = static_cast<uint16_t>(i);
  return s;
}

TEST(PlcHandshake, StartsWithTheMapsConstantsAndNoResult) {
  auto p = make(true, false, 8);
  EXPECT_EQ(word(*p, reg::kMapVersionReg), kMapVersion);
  EXPECT_EQ(word(*p, reg::kMaxPartsReg), 8);
  EXPECT_EQ(u32(*p, reg::kResultId), 0u);
  EXPECT_EQ(word(*p, reg::kIntRecords + rec::kClass), 0xFFFF);
  EXPECT_EQ(word(*p, reg::kStatus), 0);  // offline, triggers disabled
  p->set_online(true);
  EXPECT_EQ(word(*p, reg::kStatus), kStOnline);
  control(*p, kCtlTriggerEnable);
  EXPECT_EQ(word(*p, reg::kStatus), kStOnline | kStTriggerEnabled | kStReady);
}

TEST(PlcHandshake, TriggerBusyResultValidAcknowledge) {
  auto p = make();
  p->set_online(true);
  control(*p, kCtlTriggerEnable);
  control(*p, kCtlTriggerEnable | kCtlTrigger);
  EXPECT_EQ(word(*p, reg::kStatus) & (kStBusy | kStTriggerAck | kStReady), kStBusy | kStTriggerAck);
  EXPECT_EQ(u32(*p, reg::kTriggerId), 1u);
  auto t = p->wait_trigger(milliseconds(100));
  ASSERT_TRUE(t);
  EXPECT_EQ(*t, 1u);
  EXPECT_FALSE(p->wait_trigger(milliseconds(1)));  // one trigger, one take

  control(*p, kCtlTriggerEnable);  // the PLC drops TRIGGER: TRIGGER_ACK follows, still busy
  EXPECT_EQ(word(*p, reg::kStatus) & (kStBusy | kStTriggerAck), kStBusy);

  p->publish(result(*t, 2));
  const uint16_t st = await(*p, kStResultValid, kStBusy);
  EXPECT_FALSE(st & kStReady);  // latched: no trigger until the PLC has acknowledged
  EXPECT_EQ(u32(*p, reg::kResultId), 1u);
  EXPECT_EQ(u32(*p, reg::kResultTriggerId), 1u);
  EXPECT_EQ(word(*p, reg::kPartCount), 2);
  EXPECT_EQ(u32(*p, reg::kIntRecords + rec::kResultId), 1u);

  control(*p, kCtlTriggerEnable | kCtlResultAck);
  EXPECT_EQ(await(*p, kStReady, kStResultValid) & kStResultValid, 0);
  control(*p, kCtlTriggerEnable);
  EXPECT_EQ(u32(*p, reg::kResultId), 1u);  // the result stays readable after the acknowledge
}

TEST(PlcHandshake, TriggersWhileNotReadyAreMissedAndCounted) {
  auto p = make();
  p->set_online(true);
  control(*p, kCtlTrigger);  // disabled: ignored, neither accepted nor missed
  control(*p, 0);
  EXPECT_EQ(u32(*p, reg::kTriggerId), 0u);
  EXPECT_EQ(u32(*p, reg::kMissedTriggers), 0u);
  control(*p, kCtlTriggerEnable);
  control(*p, kCtlTriggerEnable | kCtlTrigger);
  control(*p, kCtlTriggerEnable);
  control(*p, kCtlTriggerEnable | kCtlTrigger);  // busy with the first
  EXPECT_EQ(u32(*p, reg::kTriggerId), 1u);
  EXPECT_EQ(u32(*p, reg::kMissedTriggers), 1u);
  EXPECT_TRUE(word(*p, reg::kStatus) & kStMissedTrigger);
  const TriggerOutcome gpio = p->request_trigger(TriggerSource::kGpio);
  EXPECT_FALSE(gpio.accepted);
  EXPECT_TRUE(gpio.missed);
  EXPECT_EQ(u32(*p, reg::kMissedTriggers), 2u);
  control(*p, kCtlTriggerEnable | kCtlTrigger | kCtlClearError);
  EXPECT_FALSE(word(*p, reg::kStatus) & kStMissedTrigger);
  EXPECT_EQ(u32(*p, reg::kMissedTriggers), 2u);  // the counter keeps counting
}

TEST(PlcHandshake, ErrorsBlockTriggersUntilCleared) {
  auto p = make(true, true);
  p->set_online(true);
  p->set_error(ErrorCode::kCameraLost);
  EXPECT_EQ(word(*p, reg::kErrorCode), 1);
  EXPECT_EQ(word(*p, reg::kStatus) & (kStError | kStReady), kStError);
  EXPECT_FALSE(p->request_trigger(TriggerSource::kGpio).accepted);
  control(*p, kCtlTriggerEnable | kCtlClearError);
  EXPECT_EQ(word(*p, reg::kErrorCode), 0);
  EXPECT_EQ(word(*p, reg::kStatus) & (kStError | kStReady), kStReady);
  const TriggerOutcome t = p->request_trigger(TriggerSource::kGpio);
  ASSERT_TRUE(t.accepted);
  p->abort_trigger(ErrorCode::kFrameFailed);  // the loop gives up on it
  EXPECT_EQ(word(*p, reg::kStatus) & (kStBusy | kStError), kStError);
  EXPECT_EQ(word(*p, reg::kErrorCode), 2);
}

TEST(PlcHandshake, GpioTriggerAckEndsWithItsResult) {
  auto p = make(false, true);
  p->set_online(true);
  const TriggerOutcome t = p->request_trigger(TriggerSource::kGpio);
  ASSERT_TRUE(t.accepted);
  EXPECT_TRUE(word(*p, reg::kStatus) & kStTriggerAck);
  p->publish(result(t.trigger_id, 1));
  const uint16_t st = await(*p, kStResultValid, kStBusy | kStTriggerAck);
  EXPECT_TRUE(st & kStReady);  // not latched: the next trigger may come before the acknowledge
}

TEST(PlcHandshake, LatchedResultHoldsAndTheNewestWaits) {
  auto p = make(true, true);
  p->set_online(true);
  p->publish(result(0, 1));
  await(*p, kStResultValid);
  EXPECT_EQ(u32(*p, reg::kResultId), 1u);
  p->publish(result(0, 2));
  p->publish(result(0, 3));  // replaces the 2-part one, which nobody will see
  std::this_thread::sleep_for(milliseconds(60));
  EXPECT_EQ(u32(*p, reg::kResultId), 1u);  // held until acknowledged
  EXPECT_EQ(word(*p, reg::kPartCount), 1);
  control(*p, kCtlTriggerEnable | kCtlResultAck);
  await(*p, kStResultValid);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (u32(*p, reg::kResultId) != 2u && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(milliseconds(1));
  EXPECT_EQ(u32(*p, reg::kResultId), 2u);
  EXPECT_EQ(word(*p, reg::kPartCount), 3);
  EXPECT_EQ(u32(*p, reg::kResultsReplaced), 1u);
}

TEST(PlcHandshake, UnlatchedResultsFollowTheLoop) {
  auto p = make(false, true);
  for (uint16_t n = 1; n <= 3; ++n) {
    p->publish(result(0, n));
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (u32(*p, reg::kResultId) != n && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(milliseconds(1));
    EXPECT_EQ(word(*p, reg::kPartCount), n);
  }
}

TEST(PlcHandshake, ClassFilterAppliesToTheNextResult) {
  auto p = make(false, true);
  const uint16_t filter = (1u << 2) | (1u << 3);
  ASSERT_EQ(p->write(reg::kClassFilter, 1, &filter), 0);
  p->publish(result(0, 4));
  await(*p, kStResultValid);
  EXPECT_EQ(word(*p, reg::kPartCount), 2);
  EXPECT_EQ(word(*p, reg::kResultClassFilter), filter);
  EXPECT_EQ(word(*p, reg::kIntRecords + rec::kClass), 2);
}

TEST(PlcHandshake, WritesOutsideTheControlBlockOrWithReservedBitsAreRefused) {
  auto p = make();
  const uint16_t one = 1, bad_bits = 0x0100, two[2] = {kCtlTriggerEnable, 0x01FF};
  EXPECT_EQ(p->write(reg::kStatus, 1, &one), 2);
  EXPECT_EQ(p->write(reg::kControlEnd, 1, &one), 2);
  EXPECT_EQ(p->write(reg::kClassFilter, 2, two), 2);  // runs past the block
  EXPECT_EQ(p->write(reg::kControl, 1, &bad_bits), 3);
  const uint16_t classes_9_up = 1u << 9;
  EXPECT_EQ(p->write(reg::kClassFilter, 1, &classes_9_up), 3);
  EXPECT_EQ(p->write(reg::kControl, 2, two), 0);  // all nine classes
  EXPECT_EQ(word(*p, reg::kClassFilter), 0x01FF);
  uint16_t w;
  EXPECT_EQ(p->read(static_cast<uint16_t>(p->size() - 1), 1, &w), 0);
  EXPECT_EQ(p->read(static_cast<uint16_t>(p->size()), 1, &w), 2);
}

TEST(PlcHandshake, HeartbeatTicks) {
  auto p = make();  // 20 ms period
  const uint16_t first = word(*p, reg::kHeartbeat);
  const auto start = std::chrono::steady_clock::now();
  // That it ticks on its own; the rate is only as good as the scheduler on a loaded machine.
  while (uint16_t(word(*p, reg::kHeartbeat) - first) < 3 &&
         std::chrono::steady_clock::now() - start < std::chrono::seconds(10))
    std::this_thread::sleep_for(milliseconds(5));
  EXPECT_GE(uint16_t(word(*p, reg::kHeartbeat) - first), 3);
  EXPECT_GE(std::chrono::steady_clock::now() - start, milliseconds(40));  // not faster than the period
}

TEST(PlcHandshake, DiagnosticsAreWordsInTheStatusBlock) {
  auto p = make();
  p->set_diagnostics({70000, 12, 1234.0, 49.0, 361234.0, 7e9, 51.0});
  EXPECT_EQ(u32(*p, reg::kFramesProcessed), 70000u);
  EXPECT_EQ(u32(*p, reg::kFramesDropped), 12u);
  EXPECT_EQ(word(*p, reg::kCaptureTime), 12);        // 1.234 ms in 0.1 ms
  EXPECT_EQ(word(*p, reg::kPreprocessTime), 0);      // 0.049 ms rounds to 0
  EXPECT_EQ(word(*p, reg::kSegmentationTime), 3612);
  EXPECT_EQ(word(*p, reg::kPoseTime), 65535);        // saturated
  EXPECT_EQ(word(*p, reg::kPublishTime), 1);
}

// What the application does on SIGTERM: READY and RESULT_VALID low, and a result published
// afterwards (the loop's last frame) never shows.
TEST(PlcHandshake, SafeStateDropsReadyAndResultAndStaysSo) {
  auto p = make();
  p->set_online(true);
  control(*p, kCtlTriggerEnable);
  p->publish(result(0, 1));
  await(*p, kStResultValid);
  p->go_safe();
  const uint16_t st = word(*p, reg::kStatus);
  EXPECT_EQ(st & (kStReady | kStResultValid | kStBusy | kStOnline), 0);
  control(*p, kCtlTriggerEnable | kCtlResultAck);
  control(*p, kCtlTriggerEnable);
  p->publish(result(0, 2));
  std::this_thread::sleep_for(milliseconds(100));
  EXPECT_EQ(word(*p, reg::kStatus) & (kStReady | kStResultValid), 0);
  EXPECT_EQ(u32(*p, reg::kResultId), 1u);
  p->set_online(true);  // e.g. the camera coming back while the service stops
  EXPECT_EQ(word(*p, reg::kStatus) & (kStReady | kStOnline), 0);
}

TEST(PlcHandshake, ConfigIsValidated) {
  EXPECT_FALSE(PlcHandshake::create({0, WordOrder::kABCD}, {}).ok());
  EXPECT_FALSE(PlcHandshake::create({4, WordOrder::kABCD}, {true, false, 1}).ok());
}

}  // namespace
}  // namespace dfgap::plc
