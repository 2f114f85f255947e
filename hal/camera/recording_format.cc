#include "hal/camera/recording_format.h"

#include <algorithm>
#include <cstdio>
#include <cstring>

#include "common/crc32.h"
#include "common/little_endian.h"

namespace dfgap::camera {
namespace {

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace


// Segment header: magic[8] version u32, index u32, created_unix_ns i64, reserved u32, crc u32.
void encode_segment_header(const SegmentHeader& h, std::span<uint8_t, kSegmentHeaderBytes> out) {
  uint8_t* p = out.data();
  std::memcpy(p, kSegmentMagic.data(), 8);
  store_le32(p + 8, kRecordingVersion);
  store_le32(p + 12, h.index);
  store_le64(p + 16, static_cast<uint64_t>(h.created_unix_ns));
  store_le32(p + 24, 0);
  store_le32(p + 28, crc32_of({p, 28}));
}

Result<SegmentHeader> decode_segment_header(std::span<const uint8_t, kSegmentHeaderBytes> in) {
  const uint8_t* p = in.data();
  if (std::memcmp(p, kSegmentMagic.data(), 8) != 0) return Error{"not a recording segment (bad magic)"};
  if (load_le32(p + 28) != crc32_of({p, 28})) return Error{"segment header CRC mismatch"};
  const uint32_t version = load_le32(p + 8);
  if (version != kRecordingVersion)
    return Error{"segment version " + std::to_string(version) + ", this reader knows " +
                 std::to_string(kRecordingVersion)};
  if (const uint32_t reserved = load_le32(p + 24); reserved != 0)
    return Error{"segment header reserved field " + std::to_string(reserved) + " (version 1 has 0)"};
  return SegmentHeader{load_le32(p + 12), static_cast<int64_t>(load_le64(p + 16))};
}

RecordHeader record_header_for(const Frame& f) {
  RecordHeader h;
  h.sequence = f.sequence;
  h.t_monotonic_ns = f.t_monotonic.count();
  h.t_driver_ns = f.t_driver.count();
  h.width = f.format.width;
  h.height = f.format.height;
  h.fourcc = fourcc_of(f.format.pixel_format);
  h.stride = f.format.stride;
  h.payload_bytes = static_cast<uint32_t>(f.data.size());
  h.payload_crc = crc32_of(f.data);
  return h;
}

// Record header: magic[4], header_bytes u32, sequence u64, t_monotonic_ns i64, t_driver_ns i64,
// width, height, fourcc, stride, payload_bytes, payload_crc, flags, header_crc (u32 each).
void encode_record_header(const RecordHeader& h, std::span<uint8_t, kRecordHeaderBytes> out) {
  uint8_t* p = out.data();
  std::memcpy(p, kRecordMagic.data(), 4);
  store_le32(p + 4, kRecordHeaderBytes);
  store_le64(p + 8, h.sequence);
  store_le64(p + 16, static_cast<uint64_t>(h.t_monotonic_ns));
  store_le64(p + 24, static_cast<uint64_t>(h.t_driver_ns));
  store_le32(p + 32, h.width);
  store_le32(p + 36, h.height);
  store_le32(p + 40, h.fourcc);
  store_le32(p + 44, h.stride);
  store_le32(p + 48, h.payload_bytes);
  store_le32(p + 52, h.payload_crc);
  store_le32(p + 56, 0);
  store_le32(p + 60, crc32_of({p, 60}));
}

Result<RecordHeader> decode_record_header(std::span<const uint8_t, kRecordHeaderBytes> in) {
  const uint8_t* p = in.data();
  if (std::memcmp(p, kRecordMagic.data(), 4) != 0) return Error{"not a frame record (bad magic)"};
  if (load_le32(p + 60) != crc32_of({p, 60})) return Error{"frame record header CRC mismatch"};
  if (load_le32(p + 4) != kRecordHeaderBytes) return Error{"frame record header size " + std::to_string(load_le32(p + 4))};
  RecordHeader h;
  h.sequence = load_le64(p + 8);
  h.t_monotonic_ns = static_cast<int64_t>(load_le64(p + 16));
  h.t_driver_ns = static_cast<int64_t>(load_le64(p + 24));
  h.width = load_le32(p + 32);
  h.height = load_le32(p + 36);
  h.fourcc = load_le32(p + 40);
  h.stride = load_le32(p + 44);
  h.payload_bytes = load_le32(p + 48);
  h.payload_crc = load_le32(p + 52);
  if (h.width == 0 || h.height == 0 || h.width > kMaxRecordedSide || h.height > kMaxRecordedSide)
    return Error{"frame record size " + std::to_string(h.width) + "x" + std::to_string(h.height) + " (1.." +
                 std::to_string(kMaxRecordedSide) + " each)"};
  if (h.t_monotonic_ns < 0 || h.t_monotonic_ns > kMaxRecordedTimeNs)
    return Error{"frame record t_monotonic " + std::to_string(h.t_monotonic_ns) + " ns out of range"};
  if (const uint32_t flags = load_le32(p + 56); flags != 0)
    return Error{"frame record flags " + std::to_string(flags) + " (version 1 has none)"};
  auto format = format_from_fourcc(h.fourcc);
  if (!format) return Error{"frame record pixel format " + fourcc_name(h.fourcc) + " unknown"};
  const std::string what = std::to_string(h.width) + "x" + std::to_string(h.height) + " " + std::string(name_of(*format));
  if (is_compressed(*format)) {
    // The stride of a compressed frame is whatever the driver reported and is not used.
    const size_t bound = packed_format(h.width, h.height, *format).bytes;
    if (h.payload_bytes == 0 || h.payload_bytes > bound)
      return Error{"frame record payload of " + std::to_string(h.payload_bytes) + " bytes for a " + what +
                   " frame (1.." + std::to_string(bound) + ")"};
    return h;
  }
  const FrameFormat layout{h.width, h.height, *format, h.stride, 0};
  if (Status s = check_layout(layout); !s) return Error{"frame record " + s.error().message};
  if (const size_t want = image_bytes(layout); h.payload_bytes != want)
    return Error{"frame record payload of " + std::to_string(h.payload_bytes) + " bytes, a " + what + " image of stride " +
                 std::to_string(h.stride) + " has " + std::to_string(want)};
  return h;
}

std::filesystem::path segment_path(const std::filesystem::path& dir, uint32_t index, bool open) {
  char name[32];
  std::snprintf(name, sizeof name, "%08u%s", index, open ? kOpenSuffix : kSegmentSuffix);
  return dir / name;
}

int64_t segment_number(const std::filesystem::path& file) {
  const std::string name = file.filename().string();
  std::string stem;
  if (ends_with(name, kOpenSuffix)) stem = name.substr(0, name.size() - std::strlen(kOpenSuffix));
  else if (ends_with(name, kSegmentSuffix)) stem = name.substr(0, name.size() - std::strlen(kSegmentSuffix));
  else return -1;
  if (stem.empty() || stem.size() > 9 || !std::all_of(stem.begin(), stem.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return -1;
  return std::stoll(stem);
}

Result<std::vector<std::filesystem::path>> list_segments(const std::filesystem::path& dir) {
  std::error_code ec;
  std::vector<std::pair<int64_t, std::filesystem::path>> found;
  for (auto it = std::filesystem::directory_iterator(dir, ec); !ec && it != std::filesystem::directory_iterator();
       it.increment(ec)) {
    const int64_t n = segment_number(it->path());
    if (n >= 0 && it->is_regular_file()) found.emplace_back(n, it->path());
  }
  if (ec) return Error{dir.string() + ": " + ec.message()};
  std::sort(found.begin(), found.end());
  std::vector<std::filesystem::path> paths;
  for (auto& [n, p] : found) paths.push_back(std::move(p));
  return paths;
}

}  // namespace dfgap::camera
