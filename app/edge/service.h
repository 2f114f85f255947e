#pragma once
// What the subcommands share: the loop's and the model's options from the configuration, the
// hand-eye transform, and the stop signals.
#include <array>
#include <atomic>
#include <optional>

#include <Eigen/Geometry>

#include "app/edge/config.h"
#include "app/edge/loop.h"
#include "app/edge/perception.h"

namespace dfgap::edge {

LoopOptions loop_options(const EdgeConfig& c);
PerceptionOptions perception_options(const EdgeConfig& c, int width, int height,
                                     const std::optional<std::array<double, 4>>& intrinsics);
std::optional<std::array<double, 4>> configured_intrinsics(const EdgeConfig& c);
std::optional<Eigen::Isometry3d> base_from_camera(const EdgeConfig& c);

// SIGINT and SIGTERM set `stop` (the handler only stores to a lock-free atomic); SIGPIPE is ignored.
void install_stop_signals(std::atomic<bool>& stop);

}  // namespace dfgap::edge
