#include "app/edge/service.h"

#include <csignal>

namespace dfgap::edge {
namespace {
std::atomic<bool>* g_stop = nullptr;
extern "C" void on_stop_signal(int) {
  if (g_stop) g_stop->store(true);
}
}  // namespace

LoopOptions loop_options(const EdgeConfig& c) {
  LoopOptions o;
  o.trigger = c.trigger.mode;
  o.trigger_timeout_ms = c.trigger.timeout_ms;
  o.frame_timeout_ms = c.camera.frame_timeout_ms;
  o.max_parts = c.model.max_parts;
  o.stats_interval_s = c.log.stats_interval_s;
  o.repeat_interval_s = c.log.repeat_interval_s;
  return o;
}

std::optional<std::array<double, 4>> configured_intrinsics(const EdgeConfig& c) {
  if (c.camera.intrinsics.size() != 4) return std::nullopt;
  return std::array<double, 4>{c.camera.intrinsics[0], c.camera.intrinsics[1], c.camera.intrinsics[2],
                               c.camera.intrinsics[3]};
}

PerceptionOptions perception_options(const EdgeConfig& c, int width, int height,
                                     const std::optional<std::array<double, 4>>& intrinsics) {
  PerceptionOptions p;
  p.model = c.model.path;
  p.threads = c.model.threads;
  p.score_threshold = c.model.score_threshold;
  p.max_parts = c.model.max_parts;
  p.width = width;
  p.height = height;
  p.intrinsics = intrinsics;
  return p;
}

std::optional<Eigen::Isometry3d> base_from_camera(const EdgeConfig& c) {
  if (!c.hand_eye) return std::nullopt;
  const auto& h = *c.hand_eye;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.rotate(Eigen::Quaterniond(h[3], h[4], h[5], h[6]).normalized());
  T.pretranslate(Eigen::Vector3d(h[0], h[1], h[2]));
  return T;
}

void install_stop_signals(std::atomic<bool>& stop) {
  g_stop = &stop;
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  std::signal(SIGPIPE, SIG_IGN);
}

}  // namespace dfgap::edge
