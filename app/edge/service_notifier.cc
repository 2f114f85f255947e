#include "app/edge/service_notifier.h"

#include <cstdio>
#include <cstdlib>

#include <systemd/sd-daemon.h>

namespace dfgap::edge {

ServiceNotifier::ServiceNotifier() {
  const char* socket = std::getenv("NOTIFY_SOCKET");
  enabled_ = socket != nullptr && *socket != '\0';
  uint64_t usec = 0;
  if (enabled_ && sd_watchdog_enabled(0, &usec) > 0) keepalive_interval_ns_ = int64_t(usec) * 1000 / 2;
}

// sd_notify opens a datagram socket, sends and closes it: no heap, no state kept between calls.
void ServiceNotifier::send(const char* state, const char* status) const {
  if (!enabled_) return;
  char message[512];
  if (state && status)
    std::snprintf(message, sizeof message, "%s\nSTATUS=%.400s", state, status);
  else if (state)
    std::snprintf(message, sizeof message, "%s", state);
  else
    std::snprintf(message, sizeof message, "STATUS=%.400s", status);
  sd_notify(0, message);
}

void ServiceNotifier::status(const char* status) const { send(nullptr, status); }
void ServiceNotifier::ready(const char* status) const { send("READY=1", status); }
void ServiceNotifier::keepalive(const char* status) const { send("WATCHDOG=1", status); }
void ServiceNotifier::stopping(const char* status) const { send("STOPPING=1", status); }

}  // namespace dfgap::edge
