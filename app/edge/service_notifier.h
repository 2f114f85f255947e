#pragma once
// The service manager's notification protocol (systemd's sd_notify(3)): ready, status lines,
// watchdog keep-alives, stopping. The only part of the application that knows the manager is
// systemd. Without NOTIFY_SOCKET (started from a shell) every call does nothing. Every call
// formats on the stack and allocates nothing, so the frame loop may make them.
#include <cstdint>

namespace dfgap::edge {

class ServiceNotifier {
 public:
  // Reads NOTIFY_SOCKET and WATCHDOG_USEC (WATCHDOG_PID naming another process disables it).
  ServiceNotifier();

  bool enabled() const { return enabled_; }
  // How often to send keep-alives: half the manager's watchdog timeout; 0 when it has none.
  int64_t keepalive_interval_ns() const { return keepalive_interval_ns_; }

  // `status` is one line for `systemctl status`; longer than 400 bytes it is cut.
  void status(const char* status) const;
  void ready(const char* status) const;
  void keepalive(const char* status) const;
  void stopping(const char* status) const;

 private:
  void send(const char* state, const char* status) const;

  bool enabled_ = false;
  int64_t keepalive_interval_ns_ = 0;
};

}  // namespace dfgap::edge
