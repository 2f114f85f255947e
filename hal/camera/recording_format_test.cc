#include "hal/camera/recording_format.h"

#include <gtest/gtest.h>

#include "common/crc32.h"
#include "hal/camera/test_util.h"

namespace dfgap::camera {
namespace {

TEST(RecordingFormat, RecordHeaderRoundTrips) {
  std::vector<uint8_t> payload;
  const Frame frame = testing::pattern_frame(7, 64, 48, payload);
  const RecordHeader h = record_header_for(frame);
  std::array<uint8_t, kRecordHeaderBytes> bytes{};
  encode_record_header(h, bytes);
  auto back = decode_record_header(bytes);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->sequence, 7u);
  EXPECT_EQ(back->width, 64u);
  EXPECT_EQ(back->height, 48u);
  EXPECT_EQ(back->fourcc, fourcc_of(PixelFormat::kYUYV));
  EXPECT_EQ(back->stride, 128u);
  EXPECT_EQ(back->payload_bytes, payload.size());
  EXPECT_EQ(back->payload_crc, crc32_of(payload));
  EXPECT_EQ(back->t_monotonic_ns, frame.t_monotonic.count());
  EXPECT_EQ(back->t_driver_ns, frame.t_driver.count());
}

TEST(RecordingFormat, EveryHeaderByteIsCovered) {
  std::vector<uint8_t> payload;
  std::array<uint8_t, kRecordHeaderBytes> bytes{};
  encode_record_header(record_header_for(testing::pattern_frame(1, 8, 8, payload)), bytes);
  for (size_t i = 0; i < bytes.size(); ++i) {
    auto copy = bytes;
    copy[i] ^= 0x10;
    EXPECT_FALSE(decode_record_header(copy).ok()) << "byte " << i;
  }
  std::array<uint8_t, kSegmentHeaderBytes> seg{};
  encode_segment_header({3, 123}, seg);
  auto h = decode_segment_header(seg);
  ASSERT_TRUE(h.ok());
  EXPECT_EQ(h->index, 3u);
  EXPECT_EQ(h->created_unix_ns, 123);
  for (size_t i = 0; i < seg.size(); ++i) {
    auto copy = seg;
    copy[i] ^= 0x01;
    EXPECT_FALSE(decode_segment_header(copy).ok()) << "byte " << i;
  }
}

TEST(RecordingFormat, KnownCrc) {
  const std::string s = "123456789";  // the CRC-32 check value
  EXPECT_EQ(crc32_of({reinterpret_cast<const uint8_t*>(s.data()), s.size()}), 0xcbf43926u);
}

TEST(RecordingFormat, SegmentNames) {
  EXPECT_EQ(segment_path("/r", 12, false), std::filesystem::path("/r/00000012.dfseg"));
  EXPECT_EQ(segment_path("/r", 12, true), std::filesystem::path("/r/00000012.dfseg.open"));
  EXPECT_EQ(segment_number("/r/00000012.dfseg"), 12);
  EXPECT_EQ(segment_number("/r/00000012.dfseg.open"), 12);
  EXPECT_EQ(segment_number("/r/notes.txt"), -1);
  EXPECT_EQ(segment_number("/r/x1.dfseg"), -1);
}

}  // namespace
}  // namespace dfgap::camera
