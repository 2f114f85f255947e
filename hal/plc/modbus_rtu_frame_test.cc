#include "hal/plc/modbus_rtu_frame.h"

#include <vector>

#include <gtest/gtest.h>

namespace dfgap::plc {
namespace {

using V = std::vector<uint8_t>;

V with_crc(V frame) {
  const uint16_t crc = modbus_crc16(frame);
  frame.push_back(static_cast<uint8_t>(crc & 0xFF));
  frame.push_back(static_cast<uint8_t>(crc >> 8));
  return frame;
}

// Feeds a frame the way the RTU reader does: only as many bytes as the check asks for.
RtuFrameCheck feed(const V& line, int slave) {
  V have;
  for (;;) {
    const RtuFrameCheck c = rtu_frame_check(have, slave);
    if (c.kind != RtuFrameCheck::kNeedMore) return c;
    EXPECT_GT(c.length, static_cast<int>(have.size()));
    if (static_cast<size_t>(c.length) > line.size()) return c;
    have.assign(line.begin(), line.begin() + c.length);
  }
}

TEST(ModbusRtuFrame, CrcOfTheSpecificationsExample) {
  // Read 1 holding register at 0 from slave 1: 01 03 00 00 00 01, CRC 84 0A on the line.
  EXPECT_EQ(with_crc({1, 3, 0, 0, 0, 1}), (V{1, 3, 0, 0, 0, 1, 0x84, 0x0A}));
}

TEST(ModbusRtuFrame, AReadIsWholeAtEightBytes) {
  const V read = with_crc({1, 3, 0, 10, 0, 2});
  EXPECT_EQ(rtu_frame_check(V{}, 1).kind, RtuFrameCheck::kNeedMore);
  EXPECT_EQ(rtu_frame_check(V{}, 1).length, 2);
  EXPECT_EQ(rtu_frame_check(V(read.begin(), read.begin() + 2), 1).length, 6);  // up to the count
  EXPECT_EQ(rtu_frame_check(V(read.begin(), read.begin() + 6), 1).length, 8);
  const RtuFrameCheck c = feed(read, 1);
  EXPECT_EQ(c.kind, RtuFrameCheck::kFrame);
  EXPECT_EQ(c.length, 8);
}

TEST(ModbusRtuFrame, AWriteMultipleIsAsLongAsItsByteCount) {
  const V write = with_crc({1, 16, 0, 0, 0, 2, 4, 0, 1, 0, 2});
  V have(write.begin(), write.begin() + 7);  // up to and including the byte count
  EXPECT_EQ(rtu_frame_check(have, 1).kind, RtuFrameCheck::kNeedMore);
  EXPECT_EQ(rtu_frame_check(have, 1).length, 13);
  const RtuFrameCheck c = feed(write, 1);
  EXPECT_EQ(c.kind, RtuFrameCheck::kFrame);
  EXPECT_EQ(c.length, 13);
}

TEST(ModbusRtuFrame, BroadcastsAreOursOtherSlavesAreNot) {
  EXPECT_EQ(feed(with_crc({0, 6, 0, 0, 0, 1}), 7).kind, RtuFrameCheck::kFrame);
  EXPECT_EQ(feed(with_crc({7, 6, 0, 0, 0, 1}), 7).kind, RtuFrameCheck::kFrame);
  EXPECT_EQ(feed(with_crc({8, 6, 0, 0, 0, 1}), 7).kind, RtuFrameCheck::kNotForUs);
  EXPECT_EQ(rtu_frame_check(V{8, 6}, 7).kind, RtuFrameCheck::kNotForUs);  // known from two bytes
}

TEST(ModbusRtuFrame, BadCrcUnknownFunctionAndOverlongAreBad) {
  V read = with_crc({1, 4, 0, 0, 0, 1});
  read.back() ^= 1;
  EXPECT_EQ(feed(read, 1).kind, RtuFrameCheck::kBad);
  EXPECT_EQ(rtu_frame_check(V{1, 0x64}, 1).kind, RtuFrameCheck::kBad);  // length not known from the code
  // Function 23's fixed part is 9 bytes and its count 255: 2 + 9 + 2 + 255 > 256, past the ADU.
  EXPECT_EQ(rtu_frame_check(V{1, 23, 0, 0, 0, 1, 0, 0, 0, 1, 255}, 1).kind, RtuFrameCheck::kBad);
  // Function 16 with the largest count a 256-byte ADU holds (2 + 5 + 2 + 247) needs it all.
  const RtuFrameCheck most = rtu_frame_check(V{1, 16, 0, 0, 0, 1, 247}, 1);
  EXPECT_EQ(most.kind, RtuFrameCheck::kNeedMore);
  EXPECT_EQ(most.length, 256);
  EXPECT_EQ(rtu_frame_check(V{1, 16, 0, 0, 0, 1, 248}, 1).kind, RtuFrameCheck::kBad);
}

}  // namespace
}  // namespace dfgap::plc
