// dfgap-notify-watchdog: systemd's side of sd_notify(3) for the emulated machine, which has no
// systemd: runs a command with NOTIFY_SOCKET, WATCHDOG_USEC and WATCHDOG_PID set, logs every
// message it sends with the time (/proc/uptime's clock, in ms), and does what WatchdogSec= does:
// once READY=1 has come, a silence of the watchdog time without WATCHDOG=1 kills the command with
// SIGABRT. SIGTERM and SIGINT are passed on. At the end it logs the keep-alives, the longest gap
// between them and how often the watchdog fired, and exits with the command's status.
//
//   dfgap-notify-watchdog --watchdog-s 10 --log /tmp/notify.log -- dfgap-edge run -c edge.toml
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>

namespace {

volatile sig_atomic_t g_forward = 0;
extern "C" void on_signal(int sig) { g_forward = sig; }

long long now_ms() {
  timespec t{};
  clock_gettime(CLOCK_BOOTTIME, &t);
  return static_cast<long long>(t.tv_sec) * 1000 + t.tv_nsec / 1000000;
}

int usage() {
  std::fprintf(stderr, "usage: dfgap-notify-watchdog --watchdog-s N --log FILE -- COMMAND [ARG...]\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  long watchdog_s = 0;
  const char* log_path = nullptr;
  int i = 1;
  for (; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--") break;
    if (a == "--watchdog-s" && i + 1 < argc) watchdog_s = std::strtol(argv[++i], nullptr, 10);
    else if (a == "--log" && i + 1 < argc) log_path = argv[++i];
    else return usage();
  }
  if (watchdog_s <= 0 || !log_path || i + 1 >= argc) return usage();
  char* const* command = argv + i + 1;
  FILE* log = std::fopen(log_path, "w");
  if (!log) {
    std::perror(log_path);
    return 2;
  }
  const std::string socket_path = std::string(log_path) + ".socket";
  ::unlink(socket_path.c_str());
  const int fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::snprintf(address.sun_path, sizeof address.sun_path, "%s", socket_path.c_str());
  if (fd < 0 || ::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0) {
    std::perror("notify socket");
    return 2;
  }
  struct sigaction sa{};
  sa.sa_handler = on_signal;
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);
  const pid_t child = ::fork();
  if (child == 0) {
    ::setenv("NOTIFY_SOCKET", socket_path.c_str(), 1);
    ::setenv("WATCHDOG_USEC", std::to_string(watchdog_s * 1000000).c_str(), 1);
    ::setenv("WATCHDOG_PID", std::to_string(::getpid()).c_str(), 1);
    ::execvp(command[0], command);
    std::perror(command[0]);
    ::_exit(127);
  }
  const long long t0 = now_ms();
  long long ready_at = -1, last_keepalive = -1, longest_gap = 0;
  int keepalives = 0, fired = 0, status = 0;
  for (;;) {
    if (g_forward) {
      ::kill(child, g_forward);
      g_forward = 0;
    }
    if (::waitpid(child, &status, WNOHANG) == child) break;
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 100) > 0) {
      char message[1024];
      const ssize_t got = ::recv(fd, message, sizeof message - 1, 0);
      if (got > 0) {
        message[got] = '\0';
        const long long t = now_ms();
        std::replace(message, message + got, '\n', '|');
        std::fprintf(log, "%lld %s\n", t, message);
        if (ready_at < 0 && std::strstr(message, "READY=1")) ready_at = last_keepalive = t;
        if (std::strncmp(message, "WATCHDOG=1", 10) == 0) {
          ++keepalives;
          longest_gap = std::max(longest_gap, t - last_keepalive);
          last_keepalive = t;
        }
        std::fflush(log);
      }
    }
    if (ready_at >= 0 && last_keepalive >= 0 && now_ms() - last_keepalive > watchdog_s * 1000) {
      ++fired;
      std::fprintf(log, "%lld WATCHDOG FIRED: %lld ms without a keep-alive; SIGABRT\n", now_ms(),
                   now_ms() - last_keepalive);
      std::fflush(log);
      ::kill(child, SIGABRT);
      last_keepalive = -1;
    }
  }
  if (ready_at >= 0 && last_keepalive >= 0) longest_gap = std::max(longest_gap, now_ms() - last_keepalive);
  std::fprintf(log, "%lld END: ran %lld ms; keep-alives %d, longest gap %lld ms, watchdog fired %d\n", now_ms(),
               now_ms() - t0, keepalives, longest_gap, fired);
  std::fclose(log);
  ::unlink(socket_path.c_str());
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  return 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}
