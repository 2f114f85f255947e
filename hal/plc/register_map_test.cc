#include "hal/plc/register_map.h"

#include <bit>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

namespace dfgap::plc {
namespace {

TEST(RegisterMap, ScalesRoundToNearestAndSaturate) {
  EXPECT_EQ(scale_to_i32(0.123456, kPositionUnitM), 12346);  // 123.456 mm -> 12346 x 0.01 mm
  EXPECT_EQ(scale_to_i32(-0.123456, kPositionUnitM), -12346);
  EXPECT_EQ(scale_to_i32(0.000005, kPositionUnitM), 1);  // half a unit rounds away from zero
  EXPECT_EQ(scale_to_i32(-0.000005, kPositionUnitM), -1);
  EXPECT_EQ(scale_to_i32(0.70710678, kUnitlessUnit), 7071);
  EXPECT_EQ(scale_to_i32(1e9, kPositionUnitM), std::numeric_limits<int32_t>::max());
  EXPECT_EQ(scale_to_i32(-1e9, kPositionUnitM), -std::numeric_limits<int32_t>::max());
  EXPECT_EQ(scale_to_i32(std::nan(""), kPositionUnitM), std::numeric_limits<int32_t>::min());
}

TEST(RegisterMap, WordOrdersOfOnePattern) {
  // Bytes A=0x11 B=0x22 C=0x33 D=0x44.
  EXPECT_EQ(split_words(0x11223344u, WordOrder::kABCD), (std::array<uint16_t, 2>{0x1122, 0x3344}));
  EXPECT_EQ(split_words(0x11223344u, WordOrder::kCDAB), (std::array<uint16_t, 2>{0x3344, 0x1122}));
  EXPECT_EQ(split_words(0x11223344u, WordOrder::kBADC), (std::array<uint16_t, 2>{0x2211, 0x4433}));
  EXPECT_EQ(split_words(0x11223344u, WordOrder::kDCBA), (std::array<uint16_t, 2>{0x4433, 0x2211}));
  for (auto o : {WordOrder::kABCD, WordOrder::kCDAB, WordOrder::kBADC, WordOrder::kDCBA}) {
    const auto w = split_words(0xDEADBEEFu, o);
    EXPECT_EQ(join_words(w[0], w[1], o), 0xDEADBEEFu) << word_order_name(o);
    auto parsed = word_order_from_name(word_order_name(o));
    ASSERT_TRUE(parsed.ok());
    EXPECT_EQ(*parsed, o);
  }
  EXPECT_FALSE(word_order_from_name("abcd").ok());
}

TEST(RegisterMap, FloatsAreIeeeBigEndianInAbcd) {
  // 1.0f is 0x3F800000, -12.5f is 0xC1480000: in ABCD the registers are the IEEE bytes in order,
  // which libmodbus 3.1.6's modbus_set_float_abcd gets wrong (it swaps the bytes).
  std::vector<uint16_t> image(4);
  RegisterMap abcd({1, WordOrder::kABCD}), cdab({1, WordOrder::kCDAB});
  abcd.put_f32(image, 0, 1.0f);
  abcd.put_f32(image, 2, -12.5f);
  EXPECT_EQ(image, (std::vector<uint16_t>{0x3F80, 0x0000, 0xC148, 0x0000}));
  EXPECT_EQ(abcd.get_f32(image, 2), -12.5f);
  cdab.put_f32(image, 0, 1.0f);
  EXPECT_EQ(image[0], 0x0000);
  EXPECT_EQ(image[1], 0x3F80);
}

TEST(RegisterMap, ConfigIsValidated) {
  EXPECT_TRUE(validate({16, WordOrder::kABCD}).ok());
  EXPECT_TRUE(validate({1, WordOrder::kDCBA}).ok());
  EXPECT_FALSE(validate({0, WordOrder::kABCD}).ok());
  EXPECT_FALSE(validate({17, WordOrder::kABCD}).ok());
  EXPECT_EQ(RegisterMap({16, WordOrder::kABCD}).size(), 3000u + 16 * 120);
  EXPECT_EQ(RegisterMap({4, WordOrder::kABCD}).size(), 3480u);
  // The int32 array of the largest map ends before the float32 array starts; a record fits one
  // read of 125 registers.
  static_assert(reg::kIntRecords + kMaxPartsCap * reg::kRecordStride <= reg::kFloatRecords);
  static_assert(rec::kBase + rec::kGroupWords == reg::kRecordUsed);
  static_assert(reg::kRecordUsed <= reg::kRecordStride && reg::kRecordUsed <= 125);
}

PartRecord drawer() {
  PartRecord p;
  p.part_class = 4;  // slider_drawer
  p.motion = 1;
  p.has_grasp = true;
  p.score = 0.9876;
  p.uncertainty = 0.0123;
  p.motion_amount = 0.15;  // pull 150 mm
  p.camera.position = {0.1234, -0.05, 0.8};
  p.camera.rotation = {std::sqrt(0.5), 0, 0, std::sqrt(0.5)};  // 90 deg about z
  p.camera.pre_grasp = {0.1234, -0.05, 0.6};
  p.camera.grasp = {0.1234, -0.05, 0.7};
  p.camera.motion_axis = {0, 0, -1};
  return p;
}

TEST(RegisterMap, EncodesRecordsInBothArrays) {
  RegisterMap map({4, WordOrder::kABCD});
  std::vector<uint16_t> image(map.size(), 0xAAAA);
  ResultSnapshot s;
  s.trigger_id = 7;
  s.frame_seq = 1234;
  s.capture_ms = 0x00012345;
  s.latency_us = 25000;
  s.capture_unix_ms = 0x0000018F'12345678ull;
  s.parts_detected = 2;
  s.count = 2;
  s.parts[0] = drawer();
  s.parts[1] = drawer();
  s.parts[1].part_class = 2;  // slider_button
  s.parts[1].motion = 2;
  s.parts[1].motion_is_rotation = true;
  s.parts[1].motion_amount = std::numbers::pi / 2;  // 90 deg
  s.parts[1].has_base = true;
  s.parts[1].base.position = {1.5, 0, 0.25};
  map.encode_result(s, 42, 0, image);

  EXPECT_EQ(map.get_u32(image, reg::kResultId), 42u);
  EXPECT_EQ(map.get_u32(image, reg::kResultTriggerId), 7u);
  EXPECT_EQ(map.get_u32(image, reg::kFrameSeq), 1234u);
  EXPECT_EQ(image[reg::kCaptureMs], 0x0001);
  EXPECT_EQ(image[reg::kCaptureMs + 1], 0x2345);
  EXPECT_EQ(map.get_u32(image, reg::kLatencyUs), 25000u);
  EXPECT_EQ((std::vector<uint16_t>(image.begin() + reg::kCaptureUnixMs, image.begin() + reg::kCaptureUnixMs + 4)),
            (std::vector<uint16_t>{0x0000, 0x018F, 0x1234, 0x5678}));
  EXPECT_EQ(image[reg::kPartCount], 2);
  EXPECT_EQ(image[reg::kPartsDetected], 2);
  EXPECT_EQ(image[reg::kControl], 0xAAAA);  // control and status blocks are not the result's
  EXPECT_EQ(image[reg::kHeaderEnd], 0);

  const size_t r0 = reg::kIntRecords, f0 = reg::kFloatRecords;
  EXPECT_EQ(map.get_u32(image, r0 + rec::kResultId), 42u);
  EXPECT_EQ(image[r0 + rec::kClass], 4);
  EXPECT_EQ(image[r0 + rec::kFlags], kRecValid | kRecGrasp);
  EXPECT_EQ(image[r0 + rec::kMotion], 1);
  EXPECT_EQ(image[r0 + rec::kIndex], 0);
  EXPECT_EQ(int32_t(map.get_u32(image, r0 + rec::kScore)), 9876);
  EXPECT_EQ(int32_t(map.get_u32(image, r0 + rec::kUncertainty)), 123);
  EXPECT_EQ(int32_t(map.get_u32(image, r0 + rec::kMotionAmount)), 15000);  // 150.00 mm
  const size_t c0 = r0 + rec::kCamera;
  EXPECT_EQ(int32_t(map.get_u32(image, c0 + rec::kPosition)), 12340);      // 123.40 mm
  EXPECT_EQ(int32_t(map.get_u32(image, c0 + rec::kPosition + 2)), -5000);  // -50.00 mm
  EXPECT_EQ(image[c0 + rec::kPosition + 2], 0xFFFF);                       // two's complement, high word first
  EXPECT_EQ(image[c0 + rec::kPosition + 3], 0xEC78);
  EXPECT_EQ(int32_t(map.get_u32(image, c0 + rec::kPosition + 4)), 80000);
  EXPECT_EQ(int32_t(map.get_u32(image, c0 + rec::kRotation)), 7071);
  EXPECT_EQ(int32_t(map.get_u32(image, c0 + rec::kRotation + 6)), 7071);
  EXPECT_EQ(int32_t(map.get_u32(image, c0 + rec::kGrasp + 4)), 70000);
  EXPECT_EQ(int32_t(map.get_u32(image, c0 + rec::kMotionAxis + 4)), -10000);
  EXPECT_EQ(image[r0 + rec::kBase], 0);  // no hand-eye: the base group stays zero

  EXPECT_EQ(image[f0 + rec::kClass], 4);
  EXPECT_FLOAT_EQ(map.get_f32(image, f0 + rec::kScore), 0.9876f);
  EXPECT_FLOAT_EQ(map.get_f32(image, f0 + rec::kMotionAmount), 150.0f);  // mm
  EXPECT_FLOAT_EQ(map.get_f32(image, f0 + rec::kCamera + rec::kPosition), 123.4f);
  EXPECT_FLOAT_EQ(map.get_f32(image, f0 + rec::kCamera + rec::kPosition + 4), 800.0f);
  EXPECT_FLOAT_EQ(map.get_f32(image, f0 + rec::kCamera + rec::kRotation + 6), float(std::sqrt(0.5)));

  const size_t r1 = reg::kIntRecords + reg::kRecordStride, f1 = reg::kFloatRecords + reg::kRecordStride;
  EXPECT_EQ(image[r1 + rec::kClass], 2);
  EXPECT_EQ(image[r1 + rec::kIndex], 1);
  EXPECT_EQ(image[r1 + rec::kFlags], kRecValid | kRecGrasp | kRecBaseFrame);
  EXPECT_EQ(int32_t(map.get_u32(image, r1 + rec::kMotionAmount)), 9000);  // 90.00 deg
  EXPECT_FLOAT_EQ(map.get_f32(image, f1 + rec::kMotionAmount), 90.0f);
  EXPECT_EQ(int32_t(map.get_u32(image, r1 + rec::kBase + rec::kPosition)), 150000);
  EXPECT_FLOAT_EQ(map.get_f32(image, f1 + rec::kBase + rec::kPosition + 4), 250.0f);

  // Empty records: zero, class 0xFFFF, but stamped with the result id like every record.
  for (int i = 2; i < 4; ++i) {
    const size_t r = reg::kIntRecords + size_t(i) * reg::kRecordStride;
    EXPECT_EQ(map.get_u32(image, r + rec::kResultId), 42u);
    EXPECT_EQ(image[r + rec::kClass], 0xFFFF);
    EXPECT_EQ(image[r + rec::kFlags], 0);
    EXPECT_EQ(image[r + rec::kIndex], i);
    EXPECT_EQ(map.get_u32(image, r + rec::kCamera + rec::kPosition), 0u);
  }
  // The gap between the arrays and each record's unused tail read zero.
  EXPECT_EQ(image[reg::kIntRecords + 4 * reg::kRecordStride], 0);
  EXPECT_EQ(image[reg::kIntRecords + reg::kRecordUsed], 0);
}

TEST(RegisterMap, ClassFilterAndMaximumLimitTheRecords) {
  RegisterMap map({2, WordOrder::kCDAB});
  std::vector<uint16_t> image(map.size());
  ResultSnapshot s;
  s.count = 4;
  s.parts_detected = 4;
  for (int i = 0; i < 4; ++i) {
    s.parts[size_t(i)] = drawer();
    s.parts[size_t(i)].part_class = static_cast<uint16_t>(i);
  }
  map.encode_result(s, 1, 0, image);
  EXPECT_EQ(image[reg::kPartCount], 2);  // the configured maximum
  EXPECT_EQ(image[reg::kPartsDetected], 4);

  map.encode_result(s, 2, (1u << 1) | (1u << 3), image);  // classes 1 and 3 only
  EXPECT_EQ(image[reg::kPartCount], 2);
  EXPECT_EQ(image[reg::kResultClassFilter], 0x000A);
  EXPECT_EQ(image[reg::kIntRecords + rec::kClass], 1);
  EXPECT_EQ(image[reg::kIntRecords + reg::kRecordStride + rec::kClass], 3);
  EXPECT_EQ(image[reg::kIntRecords + reg::kRecordStride + rec::kIndex], 1);
  // CDAB: the low word of the result id comes first.
  EXPECT_EQ(image[reg::kResultId], 2);
  EXPECT_EQ(image[reg::kResultId + 1], 0);

  map.encode_result(s, 3, 1u << 8, image);  // no part of class 8
  EXPECT_EQ(image[reg::kPartCount], 0);
  EXPECT_EQ(image[reg::kIntRecords + rec::kClass], 0xFFFF);
}

TEST(RegisterMap, ConstantsDescribeTheMap) {
  RegisterMap map({8, WordOrder::kDCBA});
  std::vector<uint16_t> image(map.size());
  map.encode_constants(image);
  EXPECT_EQ(image[reg::kMapVersionReg], kMapVersion);
  EXPECT_EQ(image[reg::kMaxPartsReg], 8);
  EXPECT_EQ(image[reg::kWordOrderReg], 3);
}

}  // namespace
}  // namespace dfgap::plc
