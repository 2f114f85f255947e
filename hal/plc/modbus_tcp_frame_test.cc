#include "hal/plc/modbus_tcp_frame.h"

#include <array>
#include <vector>

#include <gtest/gtest.h>

namespace dfgap::plc {
namespace {

int pdu_length(uint16_t protocol, uint16_t length) {
  const std::array<uint8_t, kMbapHeaderBytes> h = {0, 1, uint8_t(protocol >> 8), uint8_t(protocol),
                                                   uint8_t(length >> 8), uint8_t(length), 1};
  return mbap_pdu_length(h);
}

TEST(ModbusTcpFrame, HeaderLengthIsTheUnitIdAndThePdu) {
  EXPECT_EQ(pdu_length(0, 6), 5);    // a read: function, address, count
  EXPECT_EQ(pdu_length(0, 2), 1);    // a function code alone
  EXPECT_EQ(pdu_length(0, 254), 253);  // the largest PDU in a 260-byte ADU
  EXPECT_EQ(pdu_length(0, 1), -1);   // no room for a function code
  EXPECT_EQ(pdu_length(0, 0), -1);
  EXPECT_EQ(pdu_length(0, 255), -1);
  EXPECT_EQ(pdu_length(0, 0xFFFF), -1);
  EXPECT_EQ(pdu_length(1, 6), -1);   // not Modbus
  EXPECT_EQ(pdu_length(0x0203, 6), -1);
}

TEST(ModbusTcpFrame, APduMustHoldWhatItsFunctionSays) {
  using V = std::vector<uint8_t>;
  EXPECT_FALSE(pdu_complete(V{}));
  EXPECT_TRUE(pdu_complete(V{3, 0, 10, 0, 1}));
  EXPECT_FALSE(pdu_complete(V{3, 0, 10, 0}));
  EXPECT_TRUE(pdu_complete(V{3, 0, 10, 0, 1, 9, 9}));  // a longer one: its tail is ignored
  EXPECT_TRUE(pdu_complete(V{16, 0, 0, 0, 1, 2, 0, 7}));
  EXPECT_FALSE(pdu_complete(V{16, 0, 0, 0, 1, 2, 0}));     // the byte count says 2 values bytes
  EXPECT_FALSE(pdu_complete(V{16, 0, 0, 0, 125, 250}));    // a count no 253-byte PDU can hold
  EXPECT_FALSE(pdu_complete(V{16, 0, 0, 0}));              // not even up to the byte count
  EXPECT_TRUE(pdu_complete(V{0x11}));                      // report server id: a code alone
  EXPECT_TRUE(pdu_complete(V{0x64}));                      // unknown: answered with exception 1
}

// Found by the Modbus request fuzzer: a request with function 0xFF was answered with exception 1
// under function 0x7F (libmodbus forms function + 0x80 in a byte), a reply that reads as a normal
// one. Codes 128..255 are exception replies' and no request's: the connection is closed instead,
// as the RTU reader drops such a frame.
TEST(ModbusTcpFrame, ExceptionFunctionCodesAreNoRequest) {
  using V = std::vector<uint8_t>;
  for (int f = 0x80; f <= 0xFF; ++f) {
    SCOPED_TRACE(f);
    EXPECT_FALSE(pdu_complete(V{uint8_t(f)}));
    EXPECT_FALSE(pdu_complete(V{uint8_t(f), 0, 0, 0, 1, 0, 0, 0, 0}));
  }
  EXPECT_TRUE(pdu_complete(V{0x7F}));  // the highest request code: exception 1, as every unknown one
  EXPECT_TRUE(pdu_complete(V{0x00}));
}

}  // namespace
}  // namespace dfgap::plc
