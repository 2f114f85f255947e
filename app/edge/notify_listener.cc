#include "app/edge/notify_listener.h"

#include <sys/socket.h>
#include <sys/time.h>
#include <sys/un.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace dfgap::edge {

Result<std::unique_ptr<NotifyListener>> NotifyListener::bind(std::filesystem::path path, const char* watchdog_usec) {
  sockaddr_un address{};
  if (path.native().size() >= sizeof address.sun_path) return Error{path.string() + ": too long for a socket path"};
  ::unlink(path.c_str());
  UniqueFd fd(::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0));
  if (!fd) return Error{std::string("notify socket: ") + std::strerror(errno)};
  address.sun_family = AF_UNIX;
  std::snprintf(address.sun_path, sizeof address.sun_path, "%s", path.c_str());
  if (::bind(fd.get(), reinterpret_cast<sockaddr*>(&address), sizeof address) != 0)
    return Error{"bind " + path.string() + ": " + std::strerror(errno)};
  const timeval wait{0, 100000};
  if (::setsockopt(fd.get(), SOL_SOCKET, SO_RCVTIMEO, &wait, sizeof wait) != 0)
    return Error{"notify socket timeout: " + std::string(std::strerror(errno))};
  ::setenv("NOTIFY_SOCKET", path.c_str(), 1);
  ::setenv("WATCHDOG_USEC", watchdog_usec, 1);
  return std::unique_ptr<NotifyListener>(new NotifyListener(std::move(fd), std::move(path)));
}

NotifyListener::~NotifyListener() {
  ::unsetenv("NOTIFY_SOCKET");
  ::unsetenv("WATCHDOG_USEC");
  ::unlink(path_.c_str());
}

std::string_view NotifyListener::receive(std::span<char> buffer) const {
  const ssize_t got = ::recv(fd_.get(), buffer.data(), buffer.size(), 0);
  return got > 0 ? std::string_view(buffer.data(), static_cast<size_t>(got)) : std::string_view();
}

std::vector<std::string> NotifyListener::drain() const {
  std::vector<std::string> out;
  char message[1024];
  for (ssize_t got; (got = ::recv(fd_.get(), message, sizeof message, MSG_DONTWAIT)) > 0;)
    out.emplace_back(message, static_cast<size_t>(got));
  return out;
}

}  // namespace dfgap::edge
