#include "hal/plc/modbus_tcp_server.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstring>

#include <modbus/modbus.h>

#include "hal/plc/modbus_responder.h"
#include "hal/plc/modbus_tcp_frame.h"

namespace dfgap::plc {
namespace {

Error errno_error(const std::string& what) { return Error{what + ": " + std::strerror(errno)}; }

using Clock = std::chrono::steady_clock;

int64_t now_ns() { return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count(); }

// A peer that vanished without a word (a PLC switched off) is found within 10 + 3 x 5 s even
// while the connection is idle, when nothing would be sent to notice it.
constexpr int kKeepaliveIdleS = 10, kKeepaliveIntervalS = 5, kKeepaliveProbes = 3;

enum class Got { kAll, kClosed, kDeadline, kStop };

// Reads exactly n bytes before the deadline, however they are spread out; the stop event ends it.
Got read_by(int fd, int stop_fd, uint8_t* buf, int n, Clock::time_point deadline) {
  int have = 0;
  while (have < n) {
    const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline - Clock::now()).count();
    if (left <= 0) return Got::kDeadline;
    pollfd p[2] = {{fd, POLLIN, 0}, {stop_fd, POLLIN, 0}};
    const int r = poll(p, 2, static_cast<int>(left));
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) return Got::kClosed;
    if (p[1].revents) return Got::kStop;
    if (r == 0) continue;  // the loop's head tells the deadline from an early wake-up
    const ssize_t got = recv(fd, buf + have, static_cast<size_t>(n - have), MSG_DONTWAIT);
    if (got == 0) return Got::kClosed;
    if (got < 0) {
      if (errno == EAGAIN || errno == EINTR) continue;
      return Got::kClosed;
    }
    have += static_cast<int>(got);
  }
  return Got::kAll;
}

}  // namespace

void ModbusTcpServer::check(const TcpServerConfig& config, const ConfigProblems& fail) {
  in_addr bind{};
  if (inet_pton(AF_INET, config.bind_address.c_str(), &bind) != 1)
    fail("bind", "'" + config.bind_address + "': not an IPv4 address (a.b.c.d)");
  if (config.max_connections < 1 || config.max_connections > 500)
    fail("max_connections", std::to_string(config.max_connections) + ": expected 1..500");
  if (auto a = AddressFilter::parse(config.allow); !a) fail("allow", a.error().message);
  if (auto a = AddressFilter::parse(config.write_allow); !a) fail("write_allow", a.error().message);
  if (config.request_timeout_ms < 1) fail("request_timeout_ms", "must be > 0");
  if (config.send_timeout_ms < 1) fail("send_timeout_ms", "must be > 0");
  if (config.idle_timeout_s < 0) fail("idle_timeout_s", "must be >= 0");
}

Result<std::unique_ptr<ModbusTcpServer>> ModbusTcpServer::start(const TcpServerConfig& config,
                                                                 PlcHandshake& plc) {
  if (Status s = first_config_problem("", [&](const ConfigProblems& fail) { check(config, fail); }); !s)
    return s.error();
  auto allow = AddressFilter::parse(config.allow);
  auto write_allow = AddressFilter::parse(config.write_allow);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(config.port);
  inet_pton(AF_INET, config.bind_address.c_str(), &addr.sin_addr);

  // A peer that vanishes mid-reply must not kill the process (libmodbus sends with MSG_NOSIGNAL
  // on Linux; this covers every other write).
  std::signal(SIGPIPE, SIG_IGN);

  const std::string where = config.bind_address + ":" + std::to_string(config.port);
  UniqueFd fd(socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0));  // accepts in batches
  if (!fd) return errno_error("socket");
  const int one = 1;
  setsockopt(fd.get(), SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  if (bind(fd.get(), reinterpret_cast<sockaddr*>(&addr), sizeof addr) < 0 || listen(fd.get(), SOMAXCONN) < 0)
    return errno_error("modbus tcp " + where);
  socklen_t len = sizeof addr;
  getsockname(fd.get(), reinterpret_cast<sockaddr*>(&addr), &len);
  UniqueFd stop(eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK));
  if (!stop) return errno_error("eventfd");
  return std::unique_ptr<ModbusTcpServer>(new ModbusTcpServer(config, plc, std::move(*allow), std::move(*write_allow),
                                                              std::move(fd), std::move(stop), ntohs(addr.sin_port)));
}

ModbusTcpServer::ModbusTcpServer(const TcpServerConfig& config, PlcHandshake& plc, AddressFilter allow,
                                 AddressFilter write_allow, UniqueFd listen_fd, UniqueFd stop_fd, uint16_t port)
    : config_(config), plc_(plc), allow_(std::move(allow)), write_allow_(std::move(write_allow)),
      listen_fd_(std::move(listen_fd)), stop_fd_(std::move(stop_fd)), port_(port) {
  acceptor_ = std::thread([this] { accept_loop(); });
}

ModbusTcpServer::~ModbusTcpServer() {
  const uint64_t one = 1;
  [[maybe_unused]] ssize_t n = write(stop_fd_.get(), &one, sizeof one);  // stays readable: every thread sees it
  acceptor_.join();
}

TcpServerStats ModbusTcpServer::stats() const {
  return {accepted_, refused_address_, refused_limit_, evicted_, active_, requests_, exceptions_,
          dropped_idle_, dropped_timeout_, dropped_malformed_, dropped_not_reading_};
}

void ModbusTcpServer::reap(bool all) {
  for (auto it = connections_.begin(); it != connections_.end();) {
    Connection& c = **it;
    if (all) shutdown(c.fd.get(), SHUT_RDWR);  // wakes a thread inside modbus_receive or send
    if (all || c.done) {
      c.thread.join();
      it = connections_.erase(it);  // closes the socket
    } else {
      ++it;
    }
  }
}

void ModbusTcpServer::evict_if_full() {
  Connection* oldest = nullptr;
  int live = 0;
  for (const auto& c : connections_) {
    if (c->done || c->evicted) continue;
    ++live;
    if (!oldest || c->last_active_ns < oldest->last_active_ns) oldest = c.get();
  }
  if (live < config_.max_connections || !oldest) return;
  oldest->evicted = true;
  shutdown(oldest->fd.get(), SHUT_RDWR);  // its thread sees the end of the stream and goes
  ++evicted_;
}

void ModbusTcpServer::accept_loop() {
  for (;;) {
    pollfd p[2] = {{listen_fd_.get(), POLLIN, 0}, {stop_fd_.get(), POLLIN, 0}};
    poll(p, 2, 200);
    reap(false);
    if (p[1].revents) break;
    // A burst of clients (a flood of reconnects) is taken in one go, not one per wake-up.
    if (p[0].revents & POLLIN)
      for (int k = 0; k < 256 && admit_next(); ++k) {
      }
  }
  reap(true);
}

bool ModbusTcpServer::admit_next() {
  sockaddr_in peer{};
  socklen_t len = sizeof peer;
  UniqueFd accepted(accept4(listen_fd_.get(), reinterpret_cast<sockaddr*>(&peer), &len, SOCK_CLOEXEC));
  if (!accepted) {
    if (errno == EMFILE || errno == ENFILE) poll(nullptr, 0, 100);  // out of fds: do not spin
    return errno == ECONNABORTED || errno == EINTR;  // those leave others waiting
  }
  const uint32_t address = ntohl(peer.sin_addr.s_addr);
  if (!allow_.admits(address)) {
    ++refused_address_;
    return true;
  }
  const int fd = accepted.get();
  const int one = 1;
  setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  setsockopt(fd, SOL_SOCKET, SO_KEEPALIVE, &one, sizeof one);
  setsockopt(fd, IPPROTO_TCP, TCP_KEEPIDLE, &kKeepaliveIdleS, sizeof kKeepaliveIdleS);
  setsockopt(fd, IPPROTO_TCP, TCP_KEEPINTVL, &kKeepaliveIntervalS, sizeof kKeepaliveIntervalS);
  setsockopt(fd, IPPROTO_TCP, TCP_KEEPCNT, &kKeepaliveProbes, sizeof kKeepaliveProbes);
  timeval send_timeout{config_.send_timeout_ms / 1000, (config_.send_timeout_ms % 1000) * 1000};
  setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &send_timeout, sizeof send_timeout);
  // Replies are at most 260 bytes: 64 KiB of them is ample pipelining, and bounds what a client
  // that stops reading can make the kernel hold (autotuning would grow it to megabytes).
  const int send_buffer = 64 * 1024;
  setsockopt(fd, SOL_SOCKET, SO_SNDBUF, &send_buffer, sizeof send_buffer);

  evict_if_full();
  auto c = std::make_unique<Connection>();
  c->fd = std::move(accepted);
  c->may_write = config_.allow_writes && !config_.write_allow.empty() && write_allow_.admits(address);
  c->last_active_ns = now_ns();
  ++accepted_;
  ++active_;
  Connection& ref = *c;
  try {
    c->thread = std::thread([this, &ref] { serve(ref); });
  } catch (const std::system_error&) {  // no thread to be had: refuse rather than fail
    --active_;
    ++refused_limit_;
    return true;  // c and its socket go here
  }
  connections_.push_back(std::move(c));
  return true;
}

void ModbusTcpServer::serve(Connection& c) {
  // The address is unused: the socket is set below; libmodbus only builds and sends the replies.
  // Freeing the context leaves the socket open until the acceptor reaps this connection.
  std::unique_ptr<modbus_t, decltype(&modbus_free)> context(modbus_new_tcp("127.0.0.1", 502), &modbus_free);
  if (modbus_t* ctx = context.get()) {
    modbus_set_socket(ctx, c.fd.get());
    modbus_set_error_recovery(ctx, MODBUS_ERROR_RECOVERY_NONE);
    ModbusResponder responder(plc_, c.may_write, &exceptions_);
    uint8_t request[MODBUS_TCP_MAX_ADU_LENGTH];
    const int idle_ms = config_.idle_timeout_s > 0 ? config_.idle_timeout_s * 1000 : -1;
    for (;;) {
      pollfd p[2] = {{c.fd.get(), POLLIN, 0}, {stop_fd_.get(), POLLIN, 0}};
      const int r = poll(p, 2, idle_ms);
      if (r < 0 && errno == EINTR) continue;
      if (r == 0) ++dropped_idle_;
      if (r <= 0 || p[1].revents || !(p[0].revents & (POLLIN | POLLHUP | POLLERR))) break;
      c.last_active_ns = now_ns();
      // One deadline for the whole request: a client that sends a byte now and then holds its
      // thread no longer than a stalled one.
      const auto deadline = Clock::now() + std::chrono::milliseconds(config_.request_timeout_ms);
      Got got = read_by(c.fd.get(), stop_fd_.get(), request, kMbapHeaderBytes, deadline);
      int pdu_length = 0;
      if (got == Got::kAll) {
        pdu_length = mbap_pdu_length(std::span<const uint8_t, kMbapHeaderBytes>(request, kMbapHeaderBytes));
        if (pdu_length < 0) {
          ++dropped_malformed_;
          break;
        }
        got = read_by(c.fd.get(), stop_fd_.get(), request + kMbapHeaderBytes, pdu_length, deadline);
      }
      if (got == Got::kDeadline) ++dropped_timeout_;
      if (got != Got::kAll) break;
      // Shorter than its function code says: the stream cannot be trusted to be in step.
      if (!pdu_complete(std::span<const uint8_t>(request + kMbapHeaderBytes, static_cast<size_t>(pdu_length)))) {
        ++dropped_malformed_;
        break;
      }
      // Counted before the reply goes out (an exception too, by the responder): a client that
      // reads the metrics after its answer must see its own request.
      ++requests_;
      const int answered = responder.answer(ctx, request, kMbapHeaderBytes + pdu_length);
      if (answered < 0) {  // the client is gone, or stopped reading (timeout or a partial send)
        if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EMBBADDATA) ++dropped_not_reading_;
        break;
      }
    }
  }
  context.reset();
  --active_;
  c.done = true;
}

}  // namespace dfgap::plc
