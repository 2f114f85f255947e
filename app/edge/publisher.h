#pragma once
// A frame's parts onto the PLC interface: each part's pose and grasp target into a register
// snapshot (app/grasp/part_record.h) handed to the handshake, and the loop's counters and stage
// times into the diagnostics words. The snapshot is a member, so publishing allocates nothing.
#include <optional>

#include <Eigen/Geometry>

#include "app/edge/frame_result.h"
#include "app/grasp/grasp_target.h"
#include "hal/plc/plc_handshake.h"

namespace dfgap::edge {

class Publisher {
 public:
  // t0: CLOCK_MONOTONIC ns of the service's start (the snapshot's capture_ms counts from it).
  Publisher(plc::PlcHandshake& plc, const GraspConfig& grasp, std::optional<Eigen::Isometry3d> base_from_camera,
            int64_t t0);

  // Sets r.times.publish. The uncertainty register gets the predicted rotation RMS error in
  // radians (0 for a part without a pose, whose record has no grasp).
  void publish(FrameResult& r, const plc::LoopDiagnostics& counters);
  const plc::ResultSnapshot& last() const { return snapshot_; }

 private:
  plc::PlcHandshake& plc_;
  const GraspConfig grasp_;
  const std::optional<Eigen::Isometry3d> base_from_camera_;
  const int64_t t0_;
  plc::ResultSnapshot snapshot_;
};

}  // namespace dfgap::edge
