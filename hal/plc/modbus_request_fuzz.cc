// libFuzzer target for the Modbus request handling (deploy/fuzz.sh builds and runs it): the bytes
// a client sends, framed the way the servers frame them, answered by the responder from a real
// register image (a PlcHandshake, as the servers share), and every reply read back and checked.
// The first byte chooses the set-up: bit 0 the transport (0: TCP, 1: RTU), bit 1 whether writes
// are allowed, bits 2-5 the register map's records (1..16: the image's size), bits 6-7 the word
// order. The rest is the stream, as one connection (TCP) or one burst on the line (RTU).
//
// TCP: as ModbusTcpServer::serve does, an MBAP header, mbap_pdu_length, the PDU, pdu_complete,
// then the responder, request after request until the stream ends or is refused; a short stream
// is where the server's request deadline would end the connection. RTU: as the RTU server's
// reader does, the bytes rtu_frame_check asks for until it says whether a frame is whole and for
// slave 1 (or a broadcast), then the responder; anything else drops the rest of the burst (the
// reader skips to the next silence). Each reply must be a well-formed answer to its request: the
// transaction and unit (TCP) or slave and CRC (RTU), the function or its exception with the
// code the responder returned, the registers the image holds for a read, the echo for a write,
// and none at all for an RTU broadcast.
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <span>
#include <vector>

#include <modbus/modbus.h>

#include "hal/plc/modbus_responder.h"
#include "hal/plc/modbus_rtu_frame.h"
#include "hal/plc/modbus_tcp_frame.h"
#include "hal/plc/plc_handshake.h"

namespace {

namespace plc = dfgap::plc;

constexpr int kSlave = 1;

// DFGAP_FUZZ_TRACE=1: one line per request answered (function, code, the reply's bytes), to check what
// a seed reaches.
const bool kTrace = getenv("DFGAP_FUZZ_TRACE") != nullptr;

void trace(const char* transport, uint8_t function, int code, std::span<const uint8_t> reply) {
  if (!kTrace) return;
  std::fprintf(stderr, "%s function %u: %s %d, reply", transport, function, code ? "exception" : "answered", code);
  for (const uint8_t b : reply) std::fprintf(stderr, " %02x", b);
  std::fprintf(stderr, "\n");
}

uint16_t word_at(const uint8_t* p) { return static_cast<uint16_t>((p[0] << 8) | p[1]); }

// A server context of the given kind whose socket is one end of a socket pair; the fuzzer reads
// the replies from the other end.
struct Link {
  modbus_t* ctx = nullptr;
  int peer = -1;
  explicit Link(bool rtu) {
    int sv[2];
    if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0) __builtin_trap();
    // Never connected: only its framing and sending are used, on the socket set below.
    ctx = rtu ? modbus_new_rtu("/dev/null", 19200, 'E', 8, 1) : modbus_new_tcp("127.0.0.1", 502);
    if (!ctx) __builtin_trap();
    if (rtu && modbus_set_slave(ctx, kSlave) != 0) __builtin_trap();
    modbus_set_error_recovery(ctx, MODBUS_ERROR_RECOVERY_NONE);
    modbus_set_socket(ctx, sv[0]);
    peer = sv[1];
  }
  ~Link() {
    close(modbus_get_socket(ctx));
    modbus_free(ctx);
    close(peer);
  }
  // What the responder sent since the last call (nothing waits: it has been sent already).
  std::vector<uint8_t> reply() const {
    std::vector<uint8_t> out;
    uint8_t buf[512];
    for (;;) {
      const ssize_t n = recv(peer, buf, sizeof buf, MSG_DONTWAIT);
      if (n > 0) {
        out.insert(out.end(), buf, buf + n);
        continue;
      }
      if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK) __builtin_trap();
      return out;
    }
  }
};

// The PDU of a reply against the PDU of its request; code: what answer() returned.
void check_pdu(const plc::PlcHandshake& hs, std::span<const uint8_t> req, std::span<const uint8_t> rsp, int code) {
  if (req.empty() || rsp.empty()) __builtin_trap();
  const uint8_t function = req[0];
  if (code > 0) {
    if (rsp.size() != 2 || rsp[0] != (function | 0x80) || rsp[1] != code) __builtin_trap();
    return;
  }
  if (rsp[0] != function) __builtin_trap();
  switch (function) {
    case MODBUS_FC_READ_HOLDING_REGISTERS:
    case MODBUS_FC_READ_INPUT_REGISTERS: {
      const uint16_t address = word_at(&req[1]), count = word_at(&req[3]);
      if (rsp.size() != 2 + size_t{2} * count || rsp[1] != 2 * count) __builtin_trap();
      std::vector<uint16_t> want(count);
      if (hs.read(address, count, want.data()) != 0) __builtin_trap();
      for (size_t k = 0; k < count; ++k)
        if (word_at(&rsp[2 + 2 * k]) != want[k]) __builtin_trap();
      break;
    }
    case MODBUS_FC_WRITE_SINGLE_REGISTER:
    case MODBUS_FC_WRITE_MULTIPLE_REGISTERS:
      if (rsp.size() != 5 || std::memcmp(&rsp[1], &req[1], 4) != 0) __builtin_trap();
      break;
    default:
      __builtin_trap();  // every other function is answered with exception 1
  }
}

void run_tcp(plc::PlcHandshake& hs, bool writes, std::span<const uint8_t> stream) {
  Link link(false);
  plc::ModbusResponder responder(hs, writes);
  while (stream.size() >= plc::kMbapHeaderBytes) {
    const int pdu_length = plc::mbap_pdu_length(stream.first<plc::kMbapHeaderBytes>());
    if (pdu_length < 0 || stream.size() < plc::kMbapHeaderBytes + size_t(pdu_length)) return;
    const auto request = stream.first(plc::kMbapHeaderBytes + size_t(pdu_length));
    stream = stream.subspan(request.size());
    if (!plc::pdu_complete(request.subspan(plc::kMbapHeaderBytes))) return;
    // A buffer of the request's size: a read past it is ASan's to report.
    const std::vector<uint8_t> copy(request.begin(), request.end());
    const int code = responder.answer(link.ctx, copy.data(), static_cast<int>(copy.size()));
    if (code < 0) __builtin_trap();  // the peer is there and reading
    const std::vector<uint8_t> rsp = link.reply();
    trace("tcp", copy[plc::kMbapHeaderBytes], code, rsp);
    if (rsp.size() < plc::kMbapHeaderBytes + 2) __builtin_trap();
    if (std::memcmp(rsp.data(), copy.data(), 2) != 0 || rsp[2] != 0 || rsp[3] != 0 ||
        word_at(&rsp[4]) != rsp.size() - 6 || rsp[6] != copy[6])
      __builtin_trap();
    check_pdu(hs, std::span(copy).subspan(plc::kMbapHeaderBytes), std::span(rsp).subspan(plc::kMbapHeaderBytes),
              code);
  }
}

void run_rtu(plc::PlcHandshake& hs, bool writes, std::span<const uint8_t> line) {
  Link link(true);
  plc::ModbusResponder responder(hs, writes);
  std::vector<uint8_t> frame;
  for (;;) {
    const plc::RtuFrameCheck check = plc::rtu_frame_check(frame, kSlave);
    if (check.kind == plc::RtuFrameCheck::kNeedMore) {
      if (check.length <= static_cast<int>(frame.size())) __builtin_trap();  // it must ask for more
      const size_t want = size_t(check.length) - frame.size();
      if (line.size() < want) return;  // the byte timeout: the rest is skipped
      frame.insert(frame.end(), line.begin(), line.begin() + static_cast<ptrdiff_t>(want));
      line = line.subspan(want);
      continue;
    }
    if (check.kind != plc::RtuFrameCheck::kFrame) return;  // skipped to the next silence
    if (check.length != static_cast<int>(frame.size()) || frame.size() > MODBUS_RTU_MAX_ADU_LENGTH) __builtin_trap();
    const int code = responder.answer(link.ctx, frame.data(), static_cast<int>(frame.size()));
    if (code < 0) __builtin_trap();
    const std::vector<uint8_t> rsp = link.reply();
    trace(frame[0] == MODBUS_BROADCAST_ADDRESS ? "rtu broadcast" : "rtu", frame[1], code, rsp);
    if (frame[0] == MODBUS_BROADCAST_ADDRESS) {
      if (!rsp.empty()) __builtin_trap();  // a broadcast is never answered
    } else {
      if (rsp.size() < 4 || rsp[0] != kSlave) __builtin_trap();
      const uint16_t crc = plc::modbus_crc16(std::span(rsp).first(rsp.size() - 2));
      if (rsp[rsp.size() - 2] != (crc & 0xFF) || rsp[rsp.size() - 1] != (crc >> 8)) __builtin_trap();
      check_pdu(hs, std::span(frame).subspan(1, frame.size() - 3), std::span(rsp).subspan(1, rsp.size() - 3), code);
    }
    frame.clear();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const uint8_t setup = data[0];
  const bool rtu = setup & 1, writes = setup & 2;
  plc::RegisterMapConfig map;
  map.max_parts = 1 + ((setup >> 2) & 15);
  map.word_order = static_cast<plc::WordOrder>(setup >> 6);
  // A fresh image per input: the heartbeat's first tick is a minute away, so the image changes
  // only by the requests' writes and every read can be checked against it.
  auto hs = plc::PlcHandshake::create(map, {true, false, 60000});
  if (!hs) __builtin_trap();
  const std::span<const uint8_t> stream(data + 1, size - 1);
  if (rtu) run_rtu(**hs, writes, stream);
  else run_tcp(**hs, writes, stream);
  return 0;
}
