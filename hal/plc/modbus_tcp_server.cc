#include "hal/plc/modbus_tcp_server.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/select.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstring>

#include <modbus/modbus.h>

#include "hal/plc/modbus_responder.h"

namespace dfgap::plc {
namespace {

Error errno_error(const std::string& what) { return Error{what + ": " + std::strerror(errno)}; }

// Reads and drops n bytes that libmodbus left unread, allowing the byte timeout between bytes.
bool discard(int fd, int n, int byte_timeout_ms) {
  uint8_t junk[256];
  while (n > 0) {
    pollfd p{fd, POLLIN, 0};
    if (poll(&p, 1, byte_timeout_ms) <= 0) return false;
    const ssize_t got = recv(fd, junk, static_cast<size_t>(std::min<int>(n, sizeof junk)), 0);
    if (got <= 0) return false;
    n -= static_cast<int>(got);
  }
  return true;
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
  if (config.byte_timeout_ms < 1) fail("byte_timeout_ms", "must be > 0");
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
  UniqueFd fd(socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0));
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
  return {accepted_, refused_address_, refused_limit_, active_, requests_, exceptions_,
          dropped_timeout_, dropped_malformed_, dropped_not_reading_};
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

void ModbusTcpServer::accept_loop() {
  for (;;) {
    pollfd p[2] = {{listen_fd_.get(), POLLIN, 0}, {stop_fd_.get(), POLLIN, 0}};
    poll(p, 2, 200);
    reap(false);
    if (p[1].revents) break;
    if (!(p[0].revents & POLLIN)) continue;
    sockaddr_in peer{};
    socklen_t len = sizeof peer;
    UniqueFd accepted(accept4(listen_fd_.get(), reinterpret_cast<sockaddr*>(&peer), &len, SOCK_CLOEXEC));
    if (!accepted) {
      if (errno == EMFILE || errno == ENFILE) poll(nullptr, 0, 100);  // out of fds: do not spin
      continue;
    }
    const uint32_t address = ntohl(peer.sin_addr.s_addr);
    if (!allow_.admits(address)) {
      ++refused_address_;
      continue;
    }
    const int fd = accepted.get();
    if (active_ >= uint64_t(config_.max_connections) || fd >= FD_SETSIZE) {
      ++refused_limit_;
      continue;
    }
    const int one = 1;
    setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    timeval send_timeout{config_.send_timeout_ms / 1000, (config_.send_timeout_ms % 1000) * 1000};
    setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &send_timeout, sizeof send_timeout);
    // Replies are at most 260 bytes: 64 KiB of them is ample pipelining, and bounds what a client
    // that stops reading can make the kernel hold (autotuning would grow it to megabytes).
    const int send_buffer = 64 * 1024;
    setsockopt(fd, SOL_SOCKET, SO_SNDBUF, &send_buffer, sizeof send_buffer);

    auto c = std::make_unique<Connection>();
    c->fd = std::move(accepted);
    c->may_write = config_.allow_writes && write_allow_.admits(address);
    ++accepted_;
    ++active_;
    Connection& ref = *c;
    try {
      c->thread = std::thread([this, &ref] { serve(ref); });
    } catch (const std::system_error&) {  // no thread to be had: refuse rather than fail
      --active_;
      ++refused_limit_;
      continue;  // c and its socket go here
    }
    connections_.push_back(std::move(c));
  }
  reap(true);
}

void ModbusTcpServer::serve(Connection& c) {
  // The address is unused: the socket is set below. Freeing the context leaves the socket open
  // until the acceptor reaps this connection.
  std::unique_ptr<modbus_t, decltype(&modbus_free)> context(modbus_new_tcp("127.0.0.1", 502), &modbus_free);
  if (modbus_t* ctx = context.get()) {
    modbus_set_socket(ctx, c.fd.get());
    // libmodbus refuses microseconds >= 10^6 (and would keep its 0.5 s default): split them.
    const auto ms = static_cast<uint32_t>(config_.byte_timeout_ms);
    modbus_set_byte_timeout(ctx, ms / 1000, (ms % 1000) * 1000);
    modbus_set_error_recovery(ctx, MODBUS_ERROR_RECOVERY_NONE);
    ModbusResponder responder(plc_, c.may_write);
    uint8_t request[MODBUS_TCP_MAX_ADU_LENGTH];
    const int idle_ms = config_.idle_timeout_s > 0 ? config_.idle_timeout_s * 1000 : -1;
    for (;;) {
      pollfd p[2] = {{c.fd.get(), POLLIN, 0}, {stop_fd_.get(), POLLIN, 0}};
      if (poll(p, 2, idle_ms) <= 0 || p[1].revents || !(p[0].revents & (POLLIN | POLLHUP | POLLERR))) break;
      const int rc = modbus_receive(ctx, request);
      if (rc < 0) {
        if (errno == ETIMEDOUT) ++dropped_timeout_;
        if (errno == EMBBADDATA) ++dropped_malformed_;
        break;
      }
      // libmodbus frames a request by its function code; the MBAP header must agree.
      const int protocol = (request[2] << 8) | request[3];
      const int length = (request[4] << 8) | request[5];
      if (protocol != 0 || length < 2 || length > 254 || length < rc - 6) {
        ++dropped_malformed_;
        break;
      }
      // An unknown function: libmodbus stopped after its code; skip its body, answer exception 1.
      if (length > rc - 6 && !discard(c.fd.get(), length - (rc - 6), config_.byte_timeout_ms)) {
        ++dropped_timeout_;
        break;
      }
      const uint64_t before = responder.counters().exceptions;
      const int answered = responder.answer(ctx, request, rc);
      ++requests_;
      exceptions_ += responder.counters().exceptions - before;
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
