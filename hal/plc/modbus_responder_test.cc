#include "hal/plc/modbus_responder.h"

#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <thread>

#include <gtest/gtest.h>

namespace dfgap::plc {
namespace {

using Ctx = std::unique_ptr<modbus_t, void (*)(modbus_t*)>;

// Up to n bytes from fd, waiting at most 2 s for each chunk (a reply shorter than expected fails
// the test instead of hanging it).
ssize_t recv_up_to(int fd, uint8_t* out, size_t n) {
  size_t got = 0;
  while (got < n) {
    pollfd p{fd, POLLIN, 0};
    if (poll(&p, 1, 2000) <= 0) break;
    const ssize_t r = recv(fd, out + got, n - got, 0);
    if (r <= 0) break;
    got += static_cast<size_t>(r);
  }
  return static_cast<ssize_t>(got);
}

void close_and_free(modbus_t* c) {
  modbus_close(c);
  modbus_free(c);
}

// A libmodbus client and a libmodbus server context joined by a socket pair; the responder under
// test answers what the server context receives.
class Responder : public ::testing::Test {
 protected:
  void SetUp() override {
    auto p = PlcHandshake::create({4, WordOrder::kABCD}, {true, false, 20});
    ASSERT_TRUE(p.ok()) << p.error().message;
    plc = std::move(*p);
    int sv[2];
    ASSERT_EQ(socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv), 0);
    client.reset(modbus_new_tcp("127.0.0.1", 502));
    server.reset(modbus_new_tcp("127.0.0.1", 502));
    ASSERT_TRUE(client && server);
    modbus_set_socket(client.get(), sv[0]);
    modbus_set_socket(server.get(), sv[1]);
    modbus_set_response_timeout(client.get(), 2, 0);
  }

  // Runs `request` on the client while the responder answers one request; returns the
  // responder's exception code (0: a normal reply) and leaves the client's result in `rc`.
  int exchange(const std::function<int(modbus_t*)>& request, int& rc) {
    ModbusResponder responder(*plc, true);
    int code = -2;
    std::thread serve([&] {
      uint8_t req[MODBUS_TCP_MAX_ADU_LENGTH];
      const int n = modbus_receive(server.get(), req);
      if (n > 0) code = responder.answer(server.get(), req, n);
    });
    rc = request(client.get());
    serve.join();
    return code;
  }

  std::unique_ptr<PlcHandshake> plc;
  Ctx client{nullptr, close_and_free}, server{nullptr, close_and_free};
};

TEST_F(Responder, ReadsInsideTheImageAreAnswered) {
  const int size = static_cast<int>(plc->size());
  uint16_t got[MODBUS_MAX_READ_REGISTERS] = {};
  int rc = 0;
  EXPECT_EQ(exchange([&](modbus_t* c) { return modbus_read_registers(c, size - 3, 3, got); }, rc), 0);
  ASSERT_EQ(rc, 3) << modbus_strerror(errno);
  uint16_t want[3];
  ASSERT_EQ(plc->read(static_cast<uint16_t>(size - 3), 3, want), 0);
  EXPECT_EQ(std::vector<uint16_t>(got, got + 3), std::vector<uint16_t>(want, want + 3));
}

// Addresses past the image, up to the last one a request can name: exception 2, nothing read.
// The destination inside the responder's buffer is formed only after the check (with
// _GLIBCXX_ASSERTIONS, dfgap_plc's build, a subspan past the buffer aborts this test).
TEST_F(Responder, ReadsPastTheImageGetIllegalDataAddress) {
  const int size = static_cast<int>(plc->size());
  const std::pair<int, int> reads[] = {{size, 1}, {size - 1, 2}, {size + 100, 125}, {65535, 1}, {65411, 125}};
  for (const auto& [address, count] : reads) {
    SCOPED_TRACE(std::to_string(address) + "+" + std::to_string(count));
    uint16_t got[MODBUS_MAX_READ_REGISTERS] = {};
    int rc = 0;
    for (const bool input : {false, true}) {
      EXPECT_EQ(exchange(
                    [&](modbus_t* c) {
                      return input ? modbus_read_input_registers(c, address, count, got)
                                   : modbus_read_registers(c, address, count, got);
                    },
                    rc),
                MODBUS_EXCEPTION_ILLEGAL_DATA_ADDRESS);
      EXPECT_EQ(rc, -1);
      EXPECT_EQ(errno, EMBXILADD) << modbus_strerror(errno);
    }
  }
}

TEST_F(Responder, WritesPastTheImageGetIllegalDataAddress) {
  const int size = static_cast<int>(plc->size());
  const uint16_t values[4] = {0, 0, 0, 0};
  int rc = 0;
  EXPECT_EQ(exchange([&](modbus_t* c) { return modbus_write_registers(c, size - 2, 4, values); }, rc),
            MODBUS_EXCEPTION_ILLEGAL_DATA_ADDRESS);
  EXPECT_EQ(rc, -1);
  EXPECT_EQ(exchange([&](modbus_t* c) { return modbus_write_register(c, 65535, 1); }, rc),
            MODBUS_EXCEPTION_ILLEGAL_DATA_ADDRESS);
  EXPECT_EQ(rc, -1);
}

// Found by the Modbus request fuzzer: a write single register whose PDU (framed by its MBAP
// length, as the TCP server frames it) carries bytes after the value was applied, and then
// libmodbus answered it with exception 3 (Debian 12's refuses such an echo), so the PLC was told
// the write was refused while TRIGGER_ENABLE had been set. Now it is refused before the write.
TEST_F(Responder, AWriteSingleRegisterWithBytesAfterItsValueIsRefusedAndNotApplied) {
  const int client_fd = modbus_get_socket(client.get()), server_fd = modbus_get_socket(server.get());
  // Transaction 7, protocol 0, length 7 (unit, function, address, value and one byte more).
  const uint8_t request[] = {0, 7, 0, 0, 0, 7, 1, MODBUS_FC_WRITE_SINGLE_REGISTER, 0, reg::kControl, 0,
                             kCtlTriggerEnable, 0};
  ASSERT_EQ(send(client_fd, request, sizeof request, 0), static_cast<ssize_t>(sizeof request));
  uint8_t got[sizeof request];
  ASSERT_EQ(recv_up_to(server_fd, got, sizeof got), static_cast<ssize_t>(sizeof got));
  ModbusResponder responder(*plc, true);
  EXPECT_EQ(responder.answer(server.get(), got, sizeof got), MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE);
  EXPECT_EQ(responder.counters().exceptions, 1u);
  uint8_t reply[9];
  ASSERT_EQ(recv_up_to(client_fd, reply, sizeof reply), static_cast<ssize_t>(sizeof reply));
  EXPECT_EQ(std::vector<uint8_t>(reply, reply + 9), (std::vector<uint8_t>{0, 7, 0, 0, 0, 3, 1, 0x86, 3}));
  uint16_t control = 0xFFFF;
  ASSERT_EQ(plc->read(reg::kControl, 1, &control), 0);
  EXPECT_EQ(control, 0);
  EXPECT_FALSE(plc->status().status & kStTriggerEnabled);

  // The same write without the extra byte is applied and echoed.
  const uint8_t exact[] = {0, 8, 0, 0, 0, 6, 1, MODBUS_FC_WRITE_SINGLE_REGISTER, 0, reg::kControl, 0, kCtlTriggerEnable};
  ASSERT_EQ(send(client_fd, exact, sizeof exact, 0), static_cast<ssize_t>(sizeof exact));
  uint8_t got_exact[sizeof exact];
  ASSERT_EQ(recv_up_to(server_fd, got_exact, sizeof got_exact), static_cast<ssize_t>(sizeof got_exact));
  EXPECT_EQ(responder.answer(server.get(), got_exact, sizeof got_exact), 0);
  uint8_t echo[sizeof exact];
  ASSERT_EQ(recv_up_to(client_fd, echo, sizeof echo), static_cast<ssize_t>(sizeof echo));
  EXPECT_EQ(std::vector<uint8_t>(echo, echo + sizeof echo), std::vector<uint8_t>(exact, exact + sizeof exact));
  ASSERT_EQ(plc->read(reg::kControl, 1, &control), 0);
  EXPECT_EQ(control, kCtlTriggerEnable);
  EXPECT_TRUE(plc->status().status & kStTriggerEnabled);
}

// An RTU request carries its CRC after the body: a write single register of 8 bytes on the line
// is exact, and is applied and echoed (the check above must not count the CRC as extra bytes).
TEST_F(Responder, AnRtuWriteSingleRegisterIsApplied) {
  int sv[2];
  ASSERT_EQ(socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv), 0);
  Ctx rtu(modbus_new_rtu("/dev/null", 19200, 'E', 8, 1), [](modbus_t* c) { modbus_free(c); });
  ASSERT_TRUE(rtu);
  ASSERT_EQ(modbus_set_slave(rtu.get(), 1), 0);
  modbus_set_socket(rtu.get(), sv[0]);
  // Slave 1, write single register 0 (control) = TRIGGER_ENABLE, CRC low byte first.
  const uint8_t frame[] = {1, MODBUS_FC_WRITE_SINGLE_REGISTER, 0, reg::kControl, 0, kCtlTriggerEnable, 0x48, 0x0A};
  ModbusResponder responder(*plc, true);
  EXPECT_EQ(responder.answer(rtu.get(), frame, sizeof frame), 0);
  uint8_t echo[sizeof frame];
  ASSERT_EQ(recv_up_to(sv[1], echo, sizeof echo), static_cast<ssize_t>(sizeof echo));
  EXPECT_EQ(std::vector<uint8_t>(echo, echo + sizeof echo), std::vector<uint8_t>(frame, frame + sizeof frame));
  uint16_t control = 0;
  ASSERT_EQ(plc->read(reg::kControl, 1, &control), 0);
  EXPECT_EQ(control, kCtlTriggerEnable);
  close(sv[0]);
  close(sv[1]);
}

}  // namespace
}  // namespace dfgap::plc
