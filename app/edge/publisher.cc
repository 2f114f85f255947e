#include "app/edge/publisher.h"

#include <algorithm>
#include <numbers>

#include "app/edge/clock.h"
#include "app/grasp/part_record.h"

namespace dfgap::edge {

Publisher::Publisher(plc::PlcHandshake& plc, const GraspConfig& grasp,
                     std::optional<Eigen::Isometry3d> base_from_camera, int64_t t0)
    : plc_(plc), grasp_(grasp), base_from_camera_(std::move(base_from_camera)), t0_(t0) {}

void Publisher::publish(FrameResult& r, const plc::LoopDiagnostics& counters) {
  const int64_t start = monotonic_ns();
  plc::ResultSnapshot& s = snapshot_;
  s.trigger_id = r.trigger_id;
  s.frame_seq = static_cast<uint32_t>(r.sequence);
  s.capture_ms = static_cast<uint32_t>(std::max<int64_t>(0, r.t_capture - t0_) / 1000000);
  s.capture_unix_ms = static_cast<uint64_t>(std::max<int64_t>(0, r.t_capture_unix_ms));
  s.parts_detected = static_cast<uint16_t>(r.count);
  const int n = std::min(r.count, plc::kMaxPartsCap);
  for (int i = 0; i < n; ++i) {
    const PartResult& p = r.parts[size_t(i)];
    const auto cls = static_cast<PartClass>(std::clamp(p.part_class, 0, kNumPartClasses - 1));
    if (p.has_pose) {
      GraspPart pose;
      pose.part_class = cls;
      for (int row = 0; row < 3; ++row)
        for (int col = 0; col < 3; ++col) pose.rotation(row, col) = p.rotation[size_t(3 * row + col)];
      pose.position = Eigen::Vector3d(p.translation[0], p.translation[1], p.translation[2]);
      // The network's R is orthonormal to float precision; the quaternion wants it exact.
      const Eigen::JacobiSVD<Eigen::Matrix3d> svd(pose.rotation, Eigen::ComputeFullU | Eigen::ComputeFullV);
      pose.rotation = svd.matrixU() * svd.matrixV().transpose();
      s.parts[size_t(i)] = part_record(pose, p.score, p.sigma_rotation_deg * std::numbers::pi / 180, grasp_,
                                       base_from_camera_);
    } else {
      s.parts[size_t(i)] = plc::PartRecord{};
      s.parts[size_t(i)].part_class = static_cast<uint16_t>(cls);
      s.parts[size_t(i)].score = p.score;
    }
  }
  s.count = static_cast<uint16_t>(n);
  const int64_t now = monotonic_ns();
  s.latency_us = static_cast<uint32_t>(std::max<int64_t>(0, now - r.t_capture) / 1000);
  r.times.publish = now - start;
  // Diagnostics first: a PLC that sees the new result id then reads this frame's counters.
  plc::LoopDiagnostics d = counters;
  d.capture_us = double(r.times.capture) / 1e3;
  d.preprocess_us = double(r.times.preprocess) / 1e3;
  d.segmentation_us = double(r.times.segmentation) / 1e3;
  d.pose_us = double(r.times.pose) / 1e3;
  d.publish_us = double(r.times.publish) / 1e3;
  plc_.set_diagnostics(d);
  plc_.publish(s);
}

}  // namespace dfgap::edge
