#pragma once
// The recording format (docs/recording.md): a directory of segment files, each a 32-byte header
// and then frame records (a 64-byte header and the payload), every field little-endian and each
// header and payload under its own CRC-32, so that a reader can tell a torn write (the last
// record of a killed recorder) and a corrupted byte from a good frame, name the offset, and go on.
#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "common/result.h"
#include "hal/camera/frame.h"

namespace dfgap::camera {

inline constexpr uint32_t kRecordingVersion = 1;
inline constexpr size_t kSegmentHeaderBytes = 32;
inline constexpr size_t kRecordHeaderBytes = 64;
inline constexpr std::array<uint8_t, 8> kSegmentMagic{'D', 'F', 'G', 'A', 'P', 'R', 'E', 'C'};
inline constexpr std::array<uint8_t, 4> kRecordMagic{'D', 'F', 'F', 'R'};
// A closed segment is NNNNNNNN.dfseg; the one being written carries .open until it is closed.
inline constexpr const char* kSegmentSuffix = ".dfseg";
inline constexpr const char* kOpenSuffix = ".dfseg.open";
// Bounds a reader holds a record to, so that no product of its fields can overflow.
inline constexpr uint32_t kMaxRecordedSide = 16384;
inline constexpr int64_t kMaxRecordedTimeNs = int64_t{1} << 62;  // about 146 years of uptime

struct SegmentHeader {
  uint32_t index = 0;           // the segment's number in its recording
  int64_t created_unix_ns = 0;  // CLOCK_REALTIME when it was opened
};

struct RecordHeader {
  uint64_t sequence = 0;
  int64_t t_monotonic_ns = 0;
  int64_t t_driver_ns = 0;
  uint32_t width = 0;
  uint32_t height = 0;
  uint32_t fourcc = 0;
  uint32_t stride = 0;
  uint32_t payload_bytes = 0;
  uint32_t payload_crc = 0;
};

void encode_segment_header(const SegmentHeader& header, std::span<uint8_t, kSegmentHeaderBytes> out);
// Error: wrong magic, CRC, version, or a reserved field that is not 0.
Result<SegmentHeader> decode_segment_header(std::span<const uint8_t, kSegmentHeaderBytes> in);

RecordHeader record_header_for(const Frame& frame);
void encode_record_header(const RecordHeader& header, std::span<uint8_t, kRecordHeaderBytes> out);
// Error: wrong magic, header CRC or impossible field (the message names which): an unknown
// fourcc, a size outside 1..kMaxRecordedSide, a t_monotonic outside 0..kMaxRecordedTimeNs,
// flags, a layout the conversion cannot take (check_layout), or a payload_bytes that is not
// the uncompressed image's size (stride x height, NV12's chroma too) or, compressed, 0 or past
// the format's bound. sequence and t_driver are the source's and pass as they are.
Result<RecordHeader> decode_record_header(std::span<const uint8_t, kRecordHeaderBytes> in);

std::filesystem::path segment_path(const std::filesystem::path& dir, uint32_t index, bool open);
// The recording's segment files in order (closed and open ones; an open one is the tail of a
// recorder that was killed, or is still writing). Error: dir is not a readable directory.
Result<std::vector<std::filesystem::path>> list_segments(const std::filesystem::path& dir);
// The number in a segment file's name, or -1 when the name is not a segment's.
int64_t segment_number(const std::filesystem::path& file);

}  // namespace dfgap::camera
