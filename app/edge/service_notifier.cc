#include "app/edge/service_notifier.h"

#include <sys/time.h>

#include <algorithm>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include <systemd/sd-daemon.h>

namespace dfgap::edge {

ServiceNotifier::ServiceNotifier() {
  const char* path = std::getenv("NOTIFY_SOCKET");
  const size_t length = path ? std::strlen(path) : 0;
  // A path (or '@' for the abstract namespace) that fits; anything else is not a socket we can use.
  if (length == 0 || length >= sizeof address_.sun_path || (path[0] != '/' && path[0] != '@')) return;
  address_.sun_family = AF_UNIX;
  std::memcpy(address_.sun_path, path, length);
  if (path[0] == '@') address_.sun_path[0] = '\0';
  address_length_ = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + length + (path[0] == '@' ? 0 : 1));
  socket_.reset(::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0));
  if (!socket_) return;
  const timeval wait{1, 0};
  ::setsockopt(socket_.get(), SOL_SOCKET, SO_SNDTIMEO, &wait, sizeof wait);
  enabled_ = true;
  uint64_t usec = 0;
  if (sd_watchdog_enabled(0, &usec) > 0) keepalive_interval_ns_ = int64_t(usec) * 1000 / 2;
  sender_ = std::thread([this] { send_loop(); });
}

ServiceNotifier::~ServiceNotifier() {
  if (!sender_.joinable()) return;
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_one();
  sender_.join();
}

uint64_t ServiceNotifier::dropped() const {
  std::lock_guard lock(mutex_);
  return dropped_;
}

void ServiceNotifier::send_loop() {
  Message m;
  for (;;) {
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [this] { return count_ > 0 || stop_; });
      if (count_ == 0) return;  // stopping, and everything is sent
      m = queue_[head_];
      head_ = (head_ + 1) % kQueue;
      --count_;
    }
    if (::sendto(socket_.get(), m.text, m.length, MSG_NOSIGNAL, reinterpret_cast<const sockaddr*>(&address_),
                 address_length_) < 0) {
      std::lock_guard lock(mutex_);
      ++dropped_;
    }
  }
}

void ServiceNotifier::post(const char* state, const char* status) const {
  if (!enabled_) return;
  std::lock_guard lock(mutex_);
  if (count_ == kQueue) {  // the manager is not reading: the oldest goes, the newest is what matters
    head_ = (head_ + 1) % kQueue;
    --count_;
    ++dropped_;
  }
  Message& m = queue_[(head_ + count_) % kQueue];
  int n = 0;
  if (state && status)
    n = std::snprintf(m.text, sizeof m.text, "%s\nSTATUS=%.400s", state, status);
  else if (state)
    n = std::snprintf(m.text, sizeof m.text, "%s", state);
  else
    n = std::snprintf(m.text, sizeof m.text, "STATUS=%.400s", status);
  m.length = std::min(sizeof m.text - 1, static_cast<size_t>(std::max(n, 0)));
  ++count_;
  wake_.notify_one();
}

void ServiceNotifier::status(const char* status) const { post(nullptr, status); }
void ServiceNotifier::ready(const char* status) const { post("READY=1", status); }
void ServiceNotifier::keepalive(const char* status) const { post("WATCHDOG=1", status); }
void ServiceNotifier::stopping(const char* status) const { post("STOPPING=1", status); }

}  // namespace dfgap::edge
