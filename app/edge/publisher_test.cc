#include "app/edge/publisher.h"

#include <chrono>
#include <cmath>
#include <thread>

#include <gtest/gtest.h>

#include "app/edge/clock.h"

namespace dfgap::edge {
namespace {

FrameResult frame_with_parts() {
  FrameResult r = make_frame_result(8, 8, 4);
  r.sequence = 41;
  r.t_capture = monotonic_ns() - 5000000;  // 5 ms ago
  r.trigger_id = 7;
  r.count = 2;
  PartResult& posed = r.parts[0];
  posed.part_class = 4;  // slider_drawer
  posed.score = 0.9f;
  posed.has_pose = true;
  // 90 degrees about z, slightly off orthonormal as float network output is.
  posed.rotation = {0.f, -1.f, 0.f, 1.0001f, 0.f, 0.f, 0.f, 0.f, 1.f};
  posed.translation = {0.1f, -0.2f, 1.5f};
  posed.sigma_rotation_deg = 10.f;
  r.parts[1].part_class = 2;  // slider_button, no pose
  r.parts[1].score = 0.5f;
  r.times.capture = 1000000;
  r.times.segmentation = 300000000;
  return r;
}

TEST(Publisher, PosedPartsGetTheirGraspAndThePlcTheSnapshot) {
  auto plc = plc::PlcHandshake::create({4, plc::WordOrder::kABCD}, {false, false, 20});
  ASSERT_TRUE(plc.ok());
  Publisher pub(**plc, GraspConfig{}, std::nullopt, 0);
  FrameResult r = frame_with_parts();
  pub.publish(r, {3, 1});
  const plc::ResultSnapshot& s = pub.last();
  EXPECT_EQ(s.trigger_id, 7u);
  EXPECT_EQ(s.frame_seq, 41u);
  EXPECT_EQ(s.count, 2);
  EXPECT_EQ(s.parts_detected, 2);
  EXPECT_GE(s.latency_us, 5000u);
  const plc::PartRecord& a = s.parts[0];
  EXPECT_EQ(a.part_class, 4);
  EXPECT_NEAR(a.score, 0.9, 1e-6);
  EXPECT_NEAR(a.uncertainty, 10 * M_PI / 180, 1e-6);  // radians
  EXPECT_TRUE(a.has_grasp);
  EXPECT_FALSE(a.has_base);
  EXPECT_EQ(a.motion, uint16_t(Motion::kPullLinear));  // drawers are pulled
  EXPECT_NEAR(a.camera.position[2], 1.5, 1e-6);
  // The rotation made orthonormal, as a canonical quaternion: 90 degrees about z.
  EXPECT_NEAR(a.camera.rotation[0], std::sqrt(0.5), 1e-4);
  EXPECT_NEAR(a.camera.rotation[3], std::sqrt(0.5), 1e-4);
  const plc::PartRecord& b = s.parts[1];
  EXPECT_EQ(b.part_class, 2);
  EXPECT_FALSE(b.has_grasp);
  EXPECT_EQ(b.camera.position[2], 0);
  EXPECT_GT(r.times.publish, 0);

  // The diagnostics words, and the result in the image once the handshake's thread has it.
  uint16_t w[10];
  ASSERT_EQ((*plc)->read(plc::reg::kFramesProcessed, 9, w), 0);
  EXPECT_EQ(w[1], 3);   // frames (low word, ABCD)
  EXPECT_EQ(w[3], 1);   // dropped
  EXPECT_EQ(w[4], 10);  // capture 1 ms in 0.1 ms
  EXPECT_EQ(w[6], 3000);  // segmentation 300 ms
  for (int i = 0; i < 100 && (*plc)->status().result_id == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  uint16_t count = 0;
  ASSERT_EQ((*plc)->read(plc::reg::kPartCount, 1, &count), 0);
  EXPECT_EQ(count, 2);
}

TEST(Publisher, HandEyeFillsTheBaseFrame) {
  auto plc = plc::PlcHandshake::create({4, plc::WordOrder::kABCD}, {false, false, 20});
  ASSERT_TRUE(plc.ok());
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.pretranslate(Eigen::Vector3d(1, 2, 3));
  Publisher pub(**plc, GraspConfig{}, T, 0);
  FrameResult r = frame_with_parts();
  pub.publish(r, {});
  const plc::PartRecord& a = pub.last().parts[0];
  EXPECT_TRUE(a.has_base);
  EXPECT_NEAR(a.base.position[0], 1.1, 1e-6);
  EXPECT_NEAR(a.base.position[2], 4.5, 1e-6);
}

}  // namespace
}  // namespace dfgap::edge
