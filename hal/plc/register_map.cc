#include "hal/plc/register_map.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

namespace dfgap::plc {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

uint16_t swap_bytes(uint16_t w) { return static_cast<uint16_t>((w << 8) | (w >> 8)); }

// Where the scaled-int32 and float32 encodings of one record differ: everything else is shared.
struct Encoder {
  const RegisterMap& map;
  std::span<uint16_t> image;
  bool as_float;

  void put(size_t address, double physical, double unit) const {
    if (as_float) {
      map.put_f32(image, address, static_cast<float>(physical / unit) + 0.0f);  // no -0 for a PLC to show
    } else {
      map.put_u32(image, address, static_cast<uint32_t>(scale_to_i32(physical, unit)));
    }
  }
  // Float records carry millimetres (positions) and unitless values (quaternions, axes).
  void put_position(size_t address, double metres) const {
    put(address, metres, as_float ? 1e-3 : kPositionUnitM);
  }
  void put_unitless(size_t address, double v) const { put(address, v, as_float ? 1.0 : kUnitlessUnit); }
  template <size_t N>
  void positions(size_t address, const std::array<double, N>& v) const {
    for (size_t k = 0; k < N; ++k) put_position(address + 2 * k, v[k]);
  }
  template <size_t N>
  void unitless(size_t address, const std::array<double, N>& v) const {
    for (size_t k = 0; k < N; ++k) put_unitless(address + 2 * k, v[k]);
  }
  void group(size_t address, const FrameValues& f) const {
    positions(address + rec::kPosition, f.position);
    unitless(address + rec::kRotation, f.rotation);
    positions(address + rec::kPreGrasp, f.pre_grasp);
    positions(address + rec::kGrasp, f.grasp);
    unitless(address + rec::kGripper, f.gripper);
    unitless(address + rec::kMotionAxis, f.motion_axis);
    positions(address + rec::kMotionPivot, f.motion_pivot);
  }
  void record(size_t address, const PartRecord& p, uint16_t index) const {
    image[address + rec::kClass] = p.part_class;
    image[address + rec::kFlags] = static_cast<uint16_t>(kRecValid | (p.has_grasp ? kRecGrasp : 0) |
                                                         (p.has_base ? kRecBaseFrame : 0));
    image[address + rec::kMotion] = p.motion;
    image[address + rec::kIndex] = index;
    put_unitless(address + rec::kScore, p.score);
    put_unitless(address + rec::kUncertainty, p.uncertainty);
    if (p.motion_is_rotation) {
      put(address + rec::kMotionAmount, p.motion_amount * kRadToDeg, as_float ? 1.0 : kAngleUnitDeg);
    } else {
      put_position(address + rec::kMotionAmount, p.motion_amount);
    }
    group(address + rec::kCamera, p.camera);
    if (p.has_base) group(address + rec::kBase, p.base);
  }
};

}  // namespace

std::string_view word_order_name(WordOrder order) {
  switch (order) {
    case WordOrder::kABCD: return "ABCD";
    case WordOrder::kCDAB: return "CDAB";
    case WordOrder::kBADC: return "BADC";
    case WordOrder::kDCBA: return "DCBA";
  }
  return "?";
}

Result<WordOrder> word_order_from_name(std::string_view name) {
  for (auto o : {WordOrder::kABCD, WordOrder::kCDAB, WordOrder::kBADC, WordOrder::kDCBA})
    if (word_order_name(o) == name) return o;
  return Error{"word order '" + std::string(name) + "': expected ABCD, CDAB, BADC or DCBA"};
}

Status validate(const RegisterMapConfig& config) {
  if (config.max_parts < 1 || config.max_parts > kMaxPartsCap)
    return Error{"max_parts " + std::to_string(config.max_parts) + ": expected 1.." +
                 std::to_string(kMaxPartsCap)};
  if (static_cast<uint16_t>(config.word_order) > 3) return Error{"word order: unknown value"};
  return Status::Ok();
}

int32_t scale_to_i32(double value, double unit) {
  if (std::isnan(value)) return std::numeric_limits<int32_t>::min();
  const double scaled = std::round(value / unit);
  // INT32_MIN stays reserved for NaN: the range is symmetric.
  constexpr double kMax = std::numeric_limits<int32_t>::max();
  return static_cast<int32_t>(std::clamp(scaled, -kMax, kMax));
}

std::array<uint16_t, 2> split_words(uint32_t bits, WordOrder order) {
  const auto hi = static_cast<uint16_t>(bits >> 16), lo = static_cast<uint16_t>(bits & 0xFFFF);
  switch (order) {
    case WordOrder::kABCD: return {hi, lo};
    case WordOrder::kCDAB: return {lo, hi};
    case WordOrder::kBADC: return {swap_bytes(hi), swap_bytes(lo)};
    case WordOrder::kDCBA: return {swap_bytes(lo), swap_bytes(hi)};
  }
  return {hi, lo};
}

uint32_t join_words(uint16_t first, uint16_t second, WordOrder order) {
  uint16_t hi = first, lo = second;
  switch (order) {
    case WordOrder::kABCD: break;
    case WordOrder::kCDAB: hi = second; lo = first; break;
    case WordOrder::kBADC: hi = swap_bytes(first); lo = swap_bytes(second); break;
    case WordOrder::kDCBA: hi = swap_bytes(second); lo = swap_bytes(first); break;
  }
  return (uint32_t{hi} << 16) | lo;
}

void RegisterMap::put_u32(std::span<uint16_t> image, size_t address, uint32_t v) const {
  const auto w = split_words(v, config_.word_order);
  image[address] = w[0];
  image[address + 1] = w[1];
}

void RegisterMap::put_f32(std::span<uint16_t> image, size_t address, float v) const {
  put_u32(image, address, std::bit_cast<uint32_t>(v));
}

uint32_t RegisterMap::get_u32(std::span<const uint16_t> image, size_t address) const {
  return join_words(image[address], image[address + 1], config_.word_order);
}

float RegisterMap::get_f32(std::span<const uint16_t> image, size_t address) const {
  return std::bit_cast<float>(get_u32(image, address));
}

void RegisterMap::encode_constants(std::span<uint16_t> image) const {
  image[reg::kMapVersionReg] = kMapVersion;
  image[reg::kMaxPartsReg] = static_cast<uint16_t>(config_.max_parts);
  image[reg::kWordOrderReg] = static_cast<uint16_t>(config_.word_order);
}

void RegisterMap::encode_result(const ResultSnapshot& snapshot, uint32_t result_id,
                                uint16_t class_filter, std::span<uint16_t> image) const {
  std::fill(image.begin() + result_begin(), image.begin() + static_cast<ptrdiff_t>(size()), uint16_t{0});
  put_u32(image, reg::kResultId, result_id);
  put_u32(image, reg::kResultTriggerId, snapshot.trigger_id);
  put_u32(image, reg::kFrameSeq, snapshot.frame_seq);
  put_u32(image, reg::kCaptureMs, snapshot.capture_ms);
  put_u32(image, reg::kLatencyUs, snapshot.latency_us);
  // u64 in the same word order, extended: ABCD puts the most significant word first.
  const uint64_t unix_ms = snapshot.capture_unix_ms;
  const bool high_first = config_.word_order == WordOrder::kABCD || config_.word_order == WordOrder::kBADC;
  put_u32(image, reg::kCaptureUnixMs + (high_first ? 0 : 2), static_cast<uint32_t>(unix_ms >> 32));
  put_u32(image, reg::kCaptureUnixMs + (high_first ? 2 : 0), static_cast<uint32_t>(unix_ms));
  image[reg::kPartsDetected] = snapshot.parts_detected;
  image[reg::kResultClassFilter] = class_filter;

  const Encoder ints{*this, image, false}, floats{*this, image, true};
  const int available = std::min<int>(snapshot.count, kMaxPartsCap);
  uint16_t n = 0;
  for (int i = 0; i < available && n < config_.max_parts; ++i) {
    const PartRecord& p = snapshot.parts[static_cast<size_t>(i)];
    if (class_filter != 0 && (p.part_class >= 16 || !(class_filter & (1u << p.part_class)))) continue;
    ints.record(reg::kIntRecords + size_t{n} * reg::kRecordStride, p, n);
    floats.record(reg::kFloatRecords + size_t{n} * reg::kRecordStride, p, n);
    ++n;
  }
  image[reg::kPartCount] = n;
  for (int i = 0; i < config_.max_parts; ++i) {
    for (size_t base : {size_t{reg::kIntRecords}, size_t{reg::kFloatRecords}}) {
      const size_t r = base + size_t(i) * reg::kRecordStride;
      put_u32(image, r + rec::kResultId, result_id);
      if (i >= n) {
        image[r + rec::kClass] = 0xFFFF;
        image[r + rec::kIndex] = static_cast<uint16_t>(i);
      }
    }
  }
}

}  // namespace dfgap::plc
