// The notifier against a real datagram socket whose reader has stopped reading (a manager that
// hangs): the calls the publishing thread makes return at once, the newest messages are kept, and
// once the reader reads again they arrive. With sd_notify on the caller's thread the calls below
// block as soon as the socket's queue is full.
#include "app/edge/service_notifier.h"

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/unique_fd.h"

namespace dfgap::edge {
namespace {

using Clock = std::chrono::steady_clock;

TEST(ServiceNotifier, AManagerThatDoesNotReadHoldsNobodyUp) {
  const std::string path =
      (std::filesystem::temp_directory_path() / ("dfgap-notify-" + std::to_string(::getpid()))).string();
  ::unlink(path.c_str());
  UniqueFd manager(::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0));
  const int small = 1;  // the kernel's minimum: a few datagrams fill it
  ::setsockopt(manager.get(), SOL_SOCKET, SO_RCVBUF, &small, sizeof small);
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::snprintf(address.sun_path, sizeof address.sun_path, "%s", path.c_str());
  ASSERT_EQ(::bind(manager.get(), reinterpret_cast<sockaddr*>(&address), sizeof address), 0);
  ::setenv("NOTIFY_SOCKET", path.c_str(), 1);
  std::vector<std::string> got;
  Clock::duration longest{};
  uint64_t dropped = 0;
  {
    const ServiceNotifier notifier;
    ::unsetenv("NOTIFY_SOCKET");
    ASSERT_TRUE(notifier.enabled());
    char line[64];
    for (int i = 0; i < 300; ++i) {
      std::snprintf(line, sizeof line, "keep-alive %d", i);
      const auto t = Clock::now();
      notifier.keepalive(line);
      longest = std::max(longest, Clock::now() - t);
    }
    notifier.status("the last one");
    // Read again: what was queued arrives, the newest included.
    const auto deadline = Clock::now() + std::chrono::seconds(10);
    char message[1024];
    while (Clock::now() < deadline && (got.empty() || got.back() != "STATUS=the last one")) {
      const ssize_t n = ::recv(manager.get(), message, sizeof message, 0);
      if (n > 0) got.emplace_back(message, size_t(n));
      else ::usleep(1000);
    }
    dropped = notifier.dropped();
  }
  ::unlink(path.c_str());
  std::printf("301 messages to a socket nobody read: the longest call took %.3f ms; %zu arrived once it was "
              "read, %llu given up\n",
              std::chrono::duration<double, std::milli>(longest).count(), got.size(),
              static_cast<unsigned long long>(dropped));
  EXPECT_LT(longest, std::chrono::milliseconds(50));
  ASSERT_FALSE(got.empty());
  EXPECT_EQ(got.back(), "STATUS=the last one");
  EXPECT_GT(dropped, 0u);  // the socket held far fewer than 301
  EXPECT_EQ(got.front().rfind("WATCHDOG=1\nSTATUS=keep-alive ", 0), 0u) << got.front();
}

}  // namespace
}  // namespace dfgap::edge
