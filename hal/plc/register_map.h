#pragma once
// The Modbus register map (docs/modbus.md is its manual): the addresses of the control, status
// and result blocks, the result snapshot the loop fills, and its encoding into 16-bit words —
// every value as a scaled int32 in one array and as a float32 in a second, both in the
// configured word order. Pure data and arithmetic: no threads, no I/O, no allocation.
#include <array>
#include <cstdint>
#include <span>
#include <string_view>

#include "common/result.h"

namespace dfgap::plc {

inline constexpr int kMaxPartsCap = 16;  // the snapshot's fixed array; the map's configured maximum is 1..16
inline constexpr uint16_t kMapVersion = 1;
inline constexpr int kNumClasses = 9;  // GAPart part classes 0-8 (dataset/gapart.h); the class filter's bits

// How a 32-bit value with bytes A (most significant) B C D is laid into two registers.
enum class WordOrder : uint16_t {
  kABCD = 0,  // high word first (Modbus's big-endian convention; mbpoll -B)
  kCDAB = 1,  // low word first (mbpoll's default)
  kBADC = 2,  // high word first, bytes swapped in each word
  kDCBA = 3,  // fully little-endian
};
std::string_view word_order_name(WordOrder order);
Result<WordOrder> word_order_from_name(std::string_view name);  // "ABCD", "CDAB", "BADC", "DCBA"

struct RegisterMapConfig {
  int max_parts = kMaxPartsCap;  // records published per result (1..16)
  WordOrder word_order = WordOrder::kABCD;
};
Status validate(const RegisterMapConfig& config);

// Addresses are PDU addresses (0-based): holding / input register 40001 / 30001 is address 0.
namespace reg {
// Control block: the only words a client may write.
inline constexpr uint16_t kControl = 0;      // bits kCtl*
inline constexpr uint16_t kClassFilter = 1;  // bit c set: report class c (0-8); 0 reports every class
inline constexpr uint16_t kControlEnd = 2;   // 2..9 reserved (read 0; writes are refused)
// Status block.
inline constexpr uint16_t kStatus = 10;           // bits kSt*
inline constexpr uint16_t kErrorCode = 11;        // ErrorCode; 0 = none
inline constexpr uint16_t kHeartbeat = 12;        // +1 every heartbeat period, wraps at 65535
inline constexpr uint16_t kMapVersionReg = 13;    // kMapVersion
inline constexpr uint16_t kMaxPartsReg = 14;      // configured records per result
inline constexpr uint16_t kWordOrderReg = 15;     // WordOrder of every 32-bit value
inline constexpr uint16_t kTriggerId = 16;        // u32: triggers accepted since start
inline constexpr uint16_t kMissedTriggers = 18;   // u32: triggers refused because not ready
inline constexpr uint16_t kResultsReplaced = 20;  // u32: results replaced by a newer one while latched
// Diagnostics of the application's frame loop (the latest frame it processed, not necessarily the
// latched result): counters and per-stage times, in units of kStageTimeUnitUs, saturating.
inline constexpr uint16_t kFramesProcessed = 22;  // u32: frames through the model since start
inline constexpr uint16_t kFramesDropped = 24;    // u32: frames passed over (latest-frame policy, driver gaps)
inline constexpr uint16_t kCaptureTime = 26;      // u16: the source's frame to its RGB copy
inline constexpr uint16_t kPreprocessTime = 27;   // u16: resize and scale to the network's input
inline constexpr uint16_t kSegmentationTime = 28;  // u16: the segmentation network
inline constexpr uint16_t kPoseTime = 29;         // u16: crops and the pose network
inline constexpr uint16_t kPublishTime = 30;      // u16: grasp targets and the snapshot hand-over
// Result header (part of the snapshot: changes only together with the part records).
inline constexpr uint16_t kResultId = 32;          // u32: +1 per published result; 0 = none yet
inline constexpr uint16_t kResultTriggerId = 34;   // u32: the trigger it answers; 0 = free-running
inline constexpr uint16_t kFrameSeq = 36;          // u32: the camera frame's sequence number
inline constexpr uint16_t kCaptureMs = 38;         // u32: capture time, ms since the service started
inline constexpr uint16_t kLatencyUs = 40;         // u32: capture to publish, microseconds
inline constexpr uint16_t kCaptureUnixMs = 42;     // u64 (4 words): capture time, ms since 1970 UTC
inline constexpr uint16_t kPartCount = 46;         // records filled (after filter and maximum)
inline constexpr uint16_t kPartsDetected = 47;     // parts the model found (before filter and maximum)
inline constexpr uint16_t kResultClassFilter = 48;  // the class filter this result was made with
inline constexpr uint16_t kHeaderEnd = 49;          // 49..999 reserved (read 0)
// Part records: record i of the int32 array at kIntRecords + i * kRecordStride, of the float32
// array at kFloatRecords + i * kRecordStride.
inline constexpr uint16_t kIntRecords = 1000;
inline constexpr uint16_t kFloatRecords = 3000;
inline constexpr uint16_t kRecordStride = 120;
inline constexpr uint16_t kRecordUsed = 104;  // words of a record in use; the rest read 0
}  // namespace reg

// Word offsets inside a part record (identical in both arrays; values are int32 or float32).
namespace rec {
inline constexpr uint16_t kResultId = 0;      // u32, equal to reg::kResultId of the same snapshot
inline constexpr uint16_t kClass = 2;         // u16 GAPart class 0-8; 0xFFFF in an empty record
inline constexpr uint16_t kFlags = 3;         // u16 bits kRec*
inline constexpr uint16_t kMotion = 4;        // u16 motion code (docs/modbus.md; app/grasp/grasp_target.h)
inline constexpr uint16_t kIndex = 5;         // u16 record index
inline constexpr uint16_t kScore = 6;         // 1e-4 | unitless
inline constexpr uint16_t kUncertainty = 8;   // 1e-4 | unitless
inline constexpr uint16_t kMotionAmount = 10;  // 0.01 mm or 0.01 deg | mm or deg
inline constexpr uint16_t kCamera = 12;       // FrameGroup in the camera frame
inline constexpr uint16_t kBase = 58;         // FrameGroup in the robot base frame
// Offsets inside a frame group.
inline constexpr uint16_t kPosition = 0;      // x y z: 0.01 mm | mm
inline constexpr uint16_t kRotation = 6;      // quaternion w x y z: 1e-4 | unitless
inline constexpr uint16_t kPreGrasp = 14;     // x y z
inline constexpr uint16_t kGrasp = 20;        // x y z
inline constexpr uint16_t kGripper = 26;      // quaternion w x y z of the gripper at the grasp
inline constexpr uint16_t kMotionAxis = 34;   // unit vector x y z: 1e-4 | unitless
inline constexpr uint16_t kMotionPivot = 40;  // a point on the motion axis x y z
inline constexpr uint16_t kGroupWords = 46;
}  // namespace rec

// Control bits (reg::kControl), written by the PLC.
inline constexpr uint16_t kCtlTriggerEnable = 1u << 0;
inline constexpr uint16_t kCtlTrigger = 1u << 1;      // 0 -> 1 requests one trigger
inline constexpr uint16_t kCtlResultAck = 1u << 2;    // 0 -> 1 acknowledges the valid result
inline constexpr uint16_t kCtlClearError = 1u << 3;   // 0 -> 1 clears error code and missed-trigger
inline constexpr uint16_t kCtlDefined = 0x000F;
// Status bits (reg::kStatus).
inline constexpr uint16_t kStReady = 1u << 0;          // a trigger now would be accepted
inline constexpr uint16_t kStBusy = 1u << 1;           // a trigger is being processed
inline constexpr uint16_t kStTriggerAck = 1u << 2;     // the trigger was accepted (until TRIGGER is cleared)
inline constexpr uint16_t kStResultValid = 1u << 3;    // the result block holds an unacknowledged result
inline constexpr uint16_t kStMissedTrigger = 1u << 4;  // a trigger came while not ready (until cleared)
inline constexpr uint16_t kStError = 1u << 5;          // reg::kErrorCode is not 0
inline constexpr uint16_t kStTriggerEnabled = 1u << 6;  // echo of TRIGGER_ENABLE
inline constexpr uint16_t kStOnline = 1u << 7;          // camera and model are up
// Record flags (rec::kFlags).
inline constexpr uint16_t kRecValid = 1u << 0;       // the record holds a part (index < part count)
inline constexpr uint16_t kRecGrasp = 1u << 1;       // pre-grasp, grasp, gripper and motion are set
inline constexpr uint16_t kRecBaseFrame = 1u << 2;   // the base-frame group is set (hand-eye configured)

enum class ErrorCode : uint16_t {
  kNone = 0,
  kCameraLost = 1,       // the camera stopped delivering frames; it is being reopened
  kFrameFailed = 2,      // a frame could not be processed (counted, skipped)
  kModelFailed = 3,      // the network could not run
  kTriggerTimeout = 4,   // a trigger got no result within its deadline
  kConfig = 5,           // the configuration was refused (the service does not report ready)
  kTriggerInput = 6,     // the GPIO trigger input failed (poll, read or level error): no GPIO trigger is seen
};

inline constexpr double kStageTimeUnitUs = 100;  // the diagnostics' stage times: 0.1 ms

// The loop's diagnostics as it reports them (reg::kFramesProcessed ..).
struct LoopDiagnostics {
  uint32_t frames = 0;
  uint32_t dropped = 0;
  double capture_us = 0, preprocess_us = 0, segmentation_us = 0, pose_us = 0, publish_us = 0;
};

// Scales of the int32 array (value in the unit below = round(physical / unit)).
inline constexpr double kPositionUnitM = 1e-5;   // 0.01 mm
inline constexpr double kUnitlessUnit = 1e-4;    // quaternions, axes, score, uncertainty
inline constexpr double kAngleUnitDeg = 0.01;    // rotational motion amounts

// One part as the loop reports it. SI units: metres, radians. Positions and directions of a
// group are in that group's frame.
struct FrameValues {
  std::array<double, 3> position{};          // part origin (its bbox centre)
  std::array<double, 4> rotation{1, 0, 0, 0};  // part orientation, quaternion w x y z
  std::array<double, 3> pre_grasp{};
  std::array<double, 3> grasp{};
  std::array<double, 4> gripper{1, 0, 0, 0};   // gripper orientation at the grasp, w x y z
  std::array<double, 3> motion_axis{};         // unit
  std::array<double, 3> motion_pivot{};
};

struct PartRecord {
  uint16_t part_class = 0;    // GAPart class 0-8 (dataset/gapart.h)
  uint16_t motion = 0;        // motion code; 0 = none
  bool has_grasp = false;
  bool has_base = false;
  double score = 0;           // 0..1
  double uncertainty = 0;     // the model's, unitless
  double motion_amount = 0;   // metres for linear motions, radians for rotations
  bool motion_is_rotation = false;
  FrameValues camera;
  FrameValues base;
};

// What one result publishes. Trivially copyable and of fixed size, so the loop can hand it over
// without allocating.
struct ResultSnapshot {
  uint32_t trigger_id = 0;     // 0 when free-running
  uint32_t frame_seq = 0;
  uint32_t capture_ms = 0;     // ms since the service started
  uint32_t latency_us = 0;
  uint64_t capture_unix_ms = 0;
  uint16_t parts_detected = 0;
  uint16_t count = 0;          // parts[0, count) are set
  std::array<PartRecord, kMaxPartsCap> parts{};
};

class RegisterMap {
 public:
  explicit RegisterMap(const RegisterMapConfig& config) : config_(config) {}
  const RegisterMapConfig& config() const { return config_; }
  // Words in the image: every address below is readable.
  size_t size() const { return reg::kFloatRecords + size_t(config_.max_parts) * reg::kRecordStride; }
  // The result block: from reg::kResultId to the end of the image.
  static constexpr uint16_t result_begin() { return reg::kResultId; }

  // Writes the result header and every record of both arrays into image[result_begin(), size()):
  // parts passing class_filter (0 = all), at most max_parts of them, in order. Empty records are
  // zero but for their result id and class 0xFFFF. image must hold size() words. No allocation.
  void encode_result(const ResultSnapshot& snapshot, uint32_t result_id, uint16_t class_filter,
                     std::span<uint16_t> image) const;
  // The constant words of the status block (version, maximum, word order).
  void encode_constants(std::span<uint16_t> image) const;

  void put_u32(std::span<uint16_t> image, size_t address, uint32_t v) const;
  void put_f32(std::span<uint16_t> image, size_t address, float v) const;
  uint32_t get_u32(std::span<const uint16_t> image, size_t address) const;
  float get_f32(std::span<const uint16_t> image, size_t address) const;

 private:
  RegisterMapConfig config_;
};

// Physical value -> int32 register value in `unit`: rounded to nearest, saturated to the int32
// range; NaN becomes INT32_MIN (documented as "not a number").
int32_t scale_to_i32(double value, double unit);
// The two words of a 32-bit pattern in a word order, and back.
std::array<uint16_t, 2> split_words(uint32_t bits, WordOrder order);
uint32_t join_words(uint16_t first, uint16_t second, WordOrder order);

}  // namespace dfgap::plc
