#pragma once
// The service manager's notification protocol (systemd's sd_notify(3)): ready, status lines,
// watchdog keep-alives, stopping. The only part of the application that knows the manager is
// systemd. Without NOTIFY_SOCKET (started from a shell) every call does nothing. A call formats
// into a fixed queue and returns; a thread of its own sends, each datagram waiting at most 1 s
// for a manager that does not read, so neither the frame loop's publishing thread (the health
// check's keep-alives) nor anyone else ever waits on the manager. Nothing allocates after start.
#include <sys/socket.h>
#include <sys/un.h>

#include <array>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <thread>

#include "common/unique_fd.h"

namespace dfgap::edge {

class ServiceNotifier {
 public:
  // Reads NOTIFY_SOCKET and WATCHDOG_USEC (WATCHDOG_PID naming another process disables it).
  ServiceNotifier();
  // Sends what is queued (each at most 1 s), then stops its thread.
  ~ServiceNotifier();
  ServiceNotifier(const ServiceNotifier&) = delete;
  ServiceNotifier& operator=(const ServiceNotifier&) = delete;

  bool enabled() const { return enabled_; }
  // How often to send keep-alives: half the manager's watchdog timeout; 0 when it has none.
  int64_t keepalive_interval_ns() const { return keepalive_interval_ns_; }

  // `status` is one line for `systemctl status`; longer than 400 bytes it is cut.
  void status(const char* status) const;
  void ready(const char* status) const;
  void keepalive(const char* status) const;
  void stopping(const char* status) const;

  // Messages given up: the queue was full (the oldest went) or the manager did not take one.
  uint64_t dropped() const;

 private:
  static constexpr size_t kQueue = 16;
  struct Message {
    char text[512];
    size_t length = 0;
  };
  void post(const char* state, const char* status) const;
  void send_loop();

  bool enabled_ = false;
  int64_t keepalive_interval_ns_ = 0;
  UniqueFd socket_;
  sockaddr_un address_{};
  socklen_t address_length_ = 0;
  mutable std::mutex mutex_;
  mutable std::condition_variable wake_;
  mutable std::array<Message, kQueue> queue_;
  mutable size_t head_ = 0, count_ = 0;
  mutable uint64_t dropped_ = 0;
  bool stop_ = false;  // under mutex_
  std::thread sender_;
};

}  // namespace dfgap::edge
