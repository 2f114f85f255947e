#pragma once
// The service manager's end of the notify socket, for the programs and tests that run the
// service's health check without systemd: a datagram socket bound at a path, which NOTIFY_SOCKET
// and WATCHDOG_USEC name while the listener lives (sd_notify reads them on each send). Not the
// product's: dfgap-edge is the sender. Receiving into the caller's buffer allocates nothing.
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "common/result.h"
#include "common/unique_fd.h"

namespace dfgap::edge {

class NotifyListener {
 public:
  // watchdog_usec: WATCHDOG_USEC's value (the notifier sends keep-alives at half that interval).
  static Result<std::unique_ptr<NotifyListener>> bind(std::filesystem::path path, const char* watchdog_usec);
  NotifyListener(const NotifyListener&) = delete;
  NotifyListener& operator=(const NotifyListener&) = delete;
  // Unsets the two variables and removes the socket.
  ~NotifyListener();

  // The next message, in `buffer`; empty when none came within 100 ms.
  std::string_view receive(std::span<char> buffer) const;
  // Every message already queued, without waiting.
  std::vector<std::string> drain() const;

 private:
  NotifyListener(UniqueFd fd, std::filesystem::path path) : fd_(std::move(fd)), path_(std::move(path)) {}
  UniqueFd fd_;
  std::filesystem::path path_;
};

}  // namespace dfgap::edge
