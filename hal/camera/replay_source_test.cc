#include "hal/camera/replay_source.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <future>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/crc32.h"
#include "common/little_endian.h"
#include "hal/camera/open_source.h"
#include "hal/camera/recorder.h"
#include "hal/camera/rgb_conversion.h"
#include "hal/camera/test_util.h"

namespace dfgap::camera {
namespace {

std::filesystem::path source_dir() {
  const char* s = std::getenv("DFGAP_SOURCE_DIR");
  return s ? s : ".";
}

struct Replay {
  std::vector<uint64_t> sequences;
  std::vector<std::string> problems;
  bool all_match = true;
};

Replay replay(const std::filesystem::path& path, bool paced = false) {
  Replay out;
  ReplayConfig c;
  c.path = path;
  c.paced = paced;
  c.log = [&](const std::string& line) { out.problems.push_back(line); };
  auto src = ReplaySource::open(c);
  if (!src) {
    out.problems.push_back("open: " + src.error().message);
    return out;
  }
  Frame f;
  while ((*src)->next(std::chrono::seconds(2), f) == Grab::kFrame) {
    out.sequences.push_back(f.sequence);
    out.all_match = out.all_match && testing::matches_pattern(f);
  }
  EXPECT_EQ((*src)->stats().rejected, out.problems.size());
  return out;
}

// Five 64x48 YUYV frames (sequences 0..4) in one segment; returns the record offsets.
std::vector<uint64_t> record_five(const std::filesystem::path& dir, uint32_t odd_width_at = 99) {
  RecorderConfig c;
  c.dir = dir;
  c.min_free_bytes = 0;
  auto rec = Recorder::create(c);
  EXPECT_TRUE(rec.ok());
  std::vector<uint8_t> payload;
  std::vector<uint64_t> offsets;
  uint64_t at = kSegmentHeaderBytes;
  for (uint64_t s = 0; s < 5; ++s) {
    const Frame f = testing::pattern_frame(s, s == odd_width_at ? 32 : 64, 48, payload);
    offsets.push_back(at);
    at += kRecordHeaderBytes + f.data.size();
    EXPECT_TRUE((*rec)->write(f).ok());
  }
  EXPECT_TRUE((*rec)->close().ok());
  return offsets;
}

bool mentions(const std::vector<std::string>& lines, const std::string& a, const std::string& b) {
  for (const auto& l : lines)
    if (l.find(a) != std::string::npos && l.find(b) != std::string::npos) return true;
  return false;
}

TEST(ReplaySource, ShippedRecordingIsTheTestViewsBitExact) {
  const auto rec = source_dir() / "tests/fixtures/recordings/test-views.dfrec";
  std::vector<std::filesystem::path> views;
  for (const char* split : {"test-seen", "test-unseen"})
    for (const auto& e : std::filesystem::directory_iterator(source_dir() / "tests/fixtures/tiny" / split / "rgb"))
      views.push_back(e.path());
  std::sort(views.begin(), views.end(), [](const auto& a, const auto& b) { return a.filename() < b.filename(); });
  ASSERT_EQ(views.size(), 4u);

  ReplayConfig c;
  c.path = rec;
  std::vector<std::string> problems;
  c.log = [&](const std::string& line) { problems.push_back(line); };
  auto src = ReplaySource::open(c);
  ASSERT_TRUE(src.ok()) << src.error().message;
  EXPECT_EQ((*src)->format().width, 320u);
  EXPECT_EQ((*src)->format().pixel_format, PixelFormat::kPNG);
  auto converter = RgbConverter::create();
  ASSERT_TRUE(converter.ok());
  std::vector<uint8_t> rgb(320 * 320 * 3);
  Frame f;
  size_t n = 0;
  while ((*src)->next(std::chrono::seconds(1), f) == Grab::kFrame) {
    ASSERT_LT(n, views.size());
    EXPECT_EQ(f.sequence, n);
    ASSERT_TRUE((*converter)->convert(f, rgb).ok());
    cv::Mat expected = cv::imread(views[n].string(), cv::IMREAD_COLOR);
    cv::cvtColor(expected, expected, cv::COLOR_BGR2RGB);
    ASSERT_TRUE(expected.isContinuous());
    EXPECT_EQ(0, std::memcmp(expected.data, rgb.data(), rgb.size())) << "frame " << n << " vs " << views[n];
    ++n;
  }
  EXPECT_EQ(n, views.size());
  EXPECT_TRUE(problems.empty()) << problems.front();
}

TEST(ReplaySource, CorruptedPayloadIsNamedAndSkipped) {
  testing::ScratchDir dir;
  const auto offsets = record_five(dir.path());
  const auto seg = segment_path(dir.path(), 0, false);
  testing::flip_byte(seg, offsets[2] + kRecordHeaderBytes + 100);
  const Replay r = replay(dir.path());
  EXPECT_EQ(r.sequences, (std::vector<uint64_t>{0, 1, 3, 4}));
  EXPECT_TRUE(r.all_match);
  ASSERT_EQ(r.problems.size(), 1u);
  EXPECT_TRUE(mentions(r.problems, seg.string(), "offset " + std::to_string(offsets[2]))) << r.problems[0];
  EXPECT_TRUE(mentions(r.problems, "CRC", "skipped")) << r.problems[0];
}

TEST(ReplaySource, CorruptedRecordHeaderResynchronises) {
  testing::ScratchDir dir;
  const auto offsets = record_five(dir.path());
  testing::flip_byte(segment_path(dir.path(), 0, false), offsets[1] + 10);
  const Replay r = replay(dir.path());
  EXPECT_EQ(r.sequences, (std::vector<uint64_t>{0, 2, 3, 4}));
  EXPECT_TRUE(r.all_match);
  ASSERT_EQ(r.problems.size(), 1u);
  EXPECT_TRUE(mentions(r.problems, "offset " + std::to_string(offsets[1]), "next record at offset " +
                                                                                std::to_string(offsets[2])))
      << r.problems[0];
}

TEST(ReplaySource, TruncatedFrameIsNamedAndTheRestRead) {
  testing::ScratchDir dir;
  const auto offsets = record_five(dir.path());
  const auto seg = segment_path(dir.path(), 0, false);
  std::filesystem::resize_file(seg, offsets[4] + kRecordHeaderBytes + 10);
  Replay r = replay(dir.path());
  EXPECT_EQ(r.sequences, (std::vector<uint64_t>{0, 1, 2, 3}));
  EXPECT_TRUE(mentions(r.problems, "truncated frame 4", "offset " + std::to_string(offsets[4])));
  std::filesystem::resize_file(seg, offsets[4] + 20);  // inside the record header
  r = replay(dir.path());
  EXPECT_EQ(r.sequences.size(), 4u);
  EXPECT_TRUE(mentions(r.problems, "truncated frame record", "offset " + std::to_string(offsets[4])));
}

TEST(ReplaySource, WrongSegmentHeaderSkipsThatSegmentOnly) {
  testing::ScratchDir dir;
  record_five(dir.path());  // segment 0
  record_five(dir.path());  // continued: segment 1
  testing::flip_byte(segment_path(dir.path(), 0, false), 2);
  const Replay r = replay(dir.path());
  EXPECT_EQ(r.sequences, (std::vector<uint64_t>{0, 1, 2, 3, 4}));
  EXPECT_TRUE(mentions(r.problems, "00000000.dfseg: offset 0", "bad magic"));
}

TEST(ReplaySource, FrameOfAnotherSizeIsSkipped) {
  testing::ScratchDir dir;
  record_five(dir.path(), 3);
  const Replay r = replay(dir.path());
  EXPECT_EQ(r.sequences, (std::vector<uint64_t>{0, 1, 2, 4}));
  EXPECT_TRUE(mentions(r.problems, "frame 3 is 32x48", "skipped"));
}

// A record as a recorder with a bug would write it: any header fields, a good header CRC.
struct RawRecord {
  RecordHeader header;
  std::vector<uint8_t> payload;
  uint32_t flags = 0;
};

RawRecord good_record(uint64_t sequence) {
  RawRecord r;
  const Frame f = testing::pattern_frame(sequence, 64, 48, r.payload);
  r.header = record_header_for(f);
  return r;
}

// Writes segment `index` of records; returns each record's offset.
std::vector<uint64_t> write_segment(const std::filesystem::path& file, uint32_t index, const std::vector<RawRecord>& records,
                                    uint32_t reserved = 0) {
  std::array<uint8_t, kSegmentHeaderBytes> sh{};
  encode_segment_header({index, 1}, sh);
  store_le32(sh.data() + 24, reserved);
  store_le32(sh.data() + 28, crc32_of({sh.data(), 28}));
  std::ofstream out(file, std::ios::binary);
  out.write(reinterpret_cast<const char*>(sh.data()), sh.size());
  std::vector<uint64_t> offsets;
  uint64_t at = sh.size();
  for (const RawRecord& r : records) {
    RecordHeader h = r.header;
    h.payload_crc = crc32_of(r.payload);
    std::array<uint8_t, kRecordHeaderBytes> rh{};
    encode_record_header(h, rh);
    store_le32(rh.data() + 56, r.flags);
    store_le32(rh.data() + 60, crc32_of({rh.data(), 60}));
    out.write(reinterpret_cast<const char*>(rh.data()), rh.size());
    out.write(reinterpret_cast<const char*>(r.payload.data()), static_cast<std::streamsize>(r.payload.size()));
    offsets.push_back(at);
    at += rh.size() + r.payload.size();
  }
  return offsets;
}

struct BadField {
  const char* name;
  void (*spoil)(RawRecord&);
  const char* message;  // what the report must say
};

const BadField kBadFields[] = {
    {"unknown fourcc", [](RawRecord& r) { r.header.fourcc = 0x58585858; }, "pixel format XXXX unknown"},
    {"stride 0",
     [](RawRecord& r) {
       r.header.stride = 0;
       r.payload.clear();
       r.header.payload_bytes = 0;
     },
     "stride 0 is shorter than a line (128 bytes)"},
    {"stride shorter than a row",
     [](RawRecord& r) {
       r.header.stride = 100;
       r.payload.resize(100 * 48);
       r.header.payload_bytes = 100 * 48;
     },
     "stride 100 is shorter than a line (128 bytes)"},
    {"payload not stride x height",
     [](RawRecord& r) {
       r.payload.pop_back();
       r.header.payload_bytes = static_cast<uint32_t>(r.payload.size());
     },
     "payload of 6143 bytes, a 64x48 YUYV image of stride 128 has 6144"},
    {"stride x height past 32 bits",
     [](RawRecord& r) {
       r.header.stride = 0x40000000;  // x 48 wraps to 0 in 32 bits
       r.payload.clear();
       r.header.payload_bytes = 0;
     },
     "payload of 0 bytes, a 64x48 YUYV image of stride 1073741824 has 51539607552"},
    {"odd NV12 size",
     [](RawRecord& r) {
       r.header.fourcc = fourcc_of(PixelFormat::kNV12);
       r.header.width = 63;
       r.header.stride = 64;
       r.payload.resize(64 * 72);
       r.header.payload_bytes = 64 * 72;
     },
     "63x48 NV12: the width must be even"},
    {"odd YUYV width",
     [](RawRecord& r) {
       r.header.width = 63;
       r.header.stride = 128;
     },
     "63x48 YUYV: the width must be even"},
    {"width 0", [](RawRecord& r) { r.header.width = 0; }, "size 0x48"},
    {"height past the limit", [](RawRecord& r) { r.header.height = 20000; }, "size 64x20000"},
    {"flags", [](RawRecord& r) { r.flags = 4; }, "flags 4"},
    {"negative timestamp", [](RawRecord& r) { r.header.t_monotonic_ns = -5; }, "t_monotonic -5 ns out of range"},
    {"compressed payload past its bound",
     [](RawRecord& r) {
       r.header.fourcc = fourcc_of(PixelFormat::kMJPEG);
       r.header.width = r.header.height = 16;
       r.payload.resize(70000);
       r.header.payload_bytes = 70000;
     },
     "payload of 70000 bytes for a 16x16 MJPEG frame (1..66432)"},
};

// A bad record between good ones, and as the first one (which sets the recording's format): each
// is named with its offset and passed over, and the good frames all come through.
TEST(ReplaySource, RecordWithBadHeaderFieldsIsNamedAndSkipped) {
  for (const BadField& bad : kBadFields) {
    for (const size_t at : {size_t{1}, size_t{0}}) {
      SCOPED_TRACE(std::string(bad.name) + (at ? ", second record" : ", first record"));
      testing::ScratchDir dir;
      std::vector<RawRecord> records{good_record(0), good_record(1), good_record(2)};
      bad.spoil(records[at]);
      const auto offsets = write_segment(segment_path(dir.path(), 0, false), 0, records);
      const Replay r = replay(dir.path());
      EXPECT_EQ(r.sequences, at ? (std::vector<uint64_t>{0, 2}) : (std::vector<uint64_t>{1, 2}));
      EXPECT_TRUE(r.all_match);
      ASSERT_EQ(r.problems.size(), 1u) << (r.problems.empty() ? "" : r.problems[0]);
      EXPECT_TRUE(mentions(r.problems, "offset " + std::to_string(offsets[at]) + ": frame record ", bad.message))
          << r.problems[0];
      EXPECT_TRUE(mentions(r.problems, bad.message, "skipped to the next record at offset " +
                                                         std::to_string(offsets[at + 1])))
          << r.problems[0];
    }
  }
}

TEST(ReplaySource, OnlyBadRecordsIsAnErrorNotACrash) {
  for (const BadField& bad : kBadFields) {
    SCOPED_TRACE(bad.name);
    testing::ScratchDir dir;
    std::vector<RawRecord> records{good_record(0), good_record(1)};
    for (RawRecord& rec : records) bad.spoil(rec);
    write_segment(segment_path(dir.path(), 0, false), 0, records);
    ReplayConfig c;
    c.path = dir.path();
    std::vector<std::string> problems;
    c.log = [&](const std::string& line) { problems.push_back(line); };
    auto src = ReplaySource::open(c);
    ASSERT_FALSE(src.ok());
    EXPECT_NE(src.error().message.find("no readable frame"), std::string::npos) << src.error().message;
    EXPECT_TRUE(mentions(problems, "offset 32: frame record ", bad.message)) << problems.size();
  }
}

TEST(ReplaySource, SegmentHeaderFieldsAreChecked) {
  testing::ScratchDir dir;
  write_segment(segment_path(dir.path(), 0, false), 0, {good_record(0)}, 7);  // reserved not 0
  write_segment(segment_path(dir.path(), 1, false), 5, {good_record(1)});     // another segment's number
  write_segment(segment_path(dir.path(), 2, false), 2, {good_record(2)});
  const Replay r = replay(dir.path());
  EXPECT_EQ(r.sequences, (std::vector<uint64_t>{2}));
  EXPECT_TRUE(mentions(r.problems, "00000000.dfseg: offset 0: segment header reserved field 7", "segment skipped"));
  EXPECT_TRUE(mentions(r.problems, "00000001.dfseg: offset 0: the header says segment 5, the file name 1",
                       "segment skipped"));
}

TEST(ReplaySource, NothingReadableIsAnError) {
  testing::ScratchDir dir;
  EXPECT_FALSE(ReplaySource::open({dir.path()}).ok());  // empty directory
  std::ofstream(dir.path() / "00000000.dfseg") << "garbage, not a segment";
  ReplayConfig c;
  c.path = dir.path();
  c.log = [](const std::string&) {};
  auto src = ReplaySource::open(c);
  ASSERT_FALSE(src.ok());
  EXPECT_NE(src.error().message.find("no readable frame"), std::string::npos);
}

// Every payload corrupt and loop on: next() used to go round the recording for ever, so the
// loop's capture thread never heard a stop. Now the first call reports each frame once and the
// exhaustion once, and every call comes back within its timeout without reading again.
TEST(ReplaySource, LoopWhereNoFrameReadsTimesOutInsteadOfSpinning) {
  testing::ScratchDir dir;
  const auto offsets = record_five(dir.path());
  for (const uint64_t at : offsets) testing::flip_byte(segment_path(dir.path(), 0, false), at + kRecordHeaderBytes + 5);
  for (const bool paced : {false, true}) {
    SCOPED_TRACE(paced ? "paced" : "unpaced");
    ReplayConfig c;
    c.path = dir.path();
    c.loop = true;
    c.paced = paced;
    std::vector<std::string> problems;
    c.log = [&](const std::string& line) { problems.push_back(line); };
    auto src = ReplaySource::open(c);
    ASSERT_TRUE(src.ok()) << src.error().message;
    // On its own thread: a source that spins cannot be joined, so the process ends on a hang.
    auto grabs = std::async(std::launch::async, [&] {
      std::vector<std::pair<Grab, std::chrono::nanoseconds>> out;
      Frame f;
      for (int i = 0; i < 3; ++i) {
        const auto t0 = monotonic_now();
        const Grab g = (*src)->next(std::chrono::milliseconds(150), f);
        out.emplace_back(g, monotonic_now() - t0);
      }
      return out;
    });
    if (grabs.wait_for(std::chrono::seconds(10)) != std::future_status::ready) {
      ADD_FAILURE() << "next() did not come back within 10 s";
      std::_Exit(1);
    }
    const auto got = grabs.get();
    for (const auto& [g, took] : got) {
      EXPECT_EQ(g, Grab::kTimeout);
      EXPECT_LT(took, std::chrono::milliseconds(1000));
    }
    EXPECT_GE(got[2].second, std::chrono::milliseconds(140));  // waited out, not returned at once
    EXPECT_EQ((*src)->stats().rejected, 5u);                     // each frame read once, not again and again
    EXPECT_EQ((*src)->stats().delivered, 0u);
    ASSERT_EQ(problems.size(), 6u);
    EXPECT_TRUE(mentions(problems, "none of the 5 frames could be read in a whole pass", "no more frames"));
  }
}

TEST(ReplaySource, PacedByRecordedTimestamps) {
  testing::ScratchDir dir;
  record_five(dir.path());  // 20 ms apart
  const auto t0 = monotonic_now();
  EXPECT_EQ(replay(dir.path(), true).sequences.size(), 5u);
  const auto paced = monotonic_now() - t0;
  EXPECT_GE(paced, std::chrono::milliseconds(78));
  EXPECT_LT(paced, std::chrono::milliseconds(2000));
}

TEST(ReplaySource, ImageDirectoryWithBadImages) {
  testing::ScratchDir dir;
  for (int i = 0; i < 3; ++i) {
    cv::Mat m(48, 64, CV_8UC3, cv::Scalar(10 * i, 20 * i, 30 * i));
    cv::imwrite((dir.path() / ("view" + std::to_string(i) + ".png")).string(), m);
  }
  cv::imwrite((dir.path() / "view1b.png").string(), cv::Mat(32, 32, CV_8UC3, cv::Scalar(1, 2, 3)));
  std::ofstream(dir.path() / "view1c.jpg") << "not a jpeg";
  ReplayConfig c;
  c.path = dir.path();
  std::vector<std::string> problems;
  c.log = [&](const std::string& line) { problems.push_back(line); };
  auto src = ReplaySource::open(c);
  ASSERT_TRUE(src.ok()) << src.error().message;
  EXPECT_EQ((*src)->format().pixel_format, PixelFormat::kRGB24);
  Frame f;
  std::vector<int> reds;
  std::vector<std::string> names;
  while ((*src)->next(std::chrono::seconds(1), f) == Grab::kFrame) {
    ASSERT_EQ(f.data.size(), 64u * 48 * 3);
    reds.push_back(f.data[0]);  // RGB order: red first (the PNG's BGR scalar's third value)
    names.push_back((*src)->image_name(f.sequence));
  }
  EXPECT_EQ(reds, (std::vector<int>{0, 30, 60}));
  EXPECT_EQ(names, (std::vector<std::string>{"view0", "view1", "view2"}));  // the skipped ones keep their numbers
  EXPECT_EQ((*src)->image_name(99), "");
  EXPECT_TRUE(mentions(problems, "view1b.png", "image is 32x32"));
  EXPECT_TRUE(mentions(problems, "view1c.jpg", "offset 0: not a decodable"));
  EXPECT_EQ((*src)->stats().rejected, 2u);
}

// A folder of images has no timestamps: they are given the configured camera rate, which paced
// replay then keeps (here 10 fps, so three frames are 200 ms apart end to end).
TEST(ReplaySource, ImageDirectoryGetsTheConfiguredRate) {
  testing::ScratchDir dir;
  for (int i = 0; i < 3; ++i)
    cv::imwrite((dir.path() / ("view" + std::to_string(i) + ".png")).string(), cv::Mat(8, 8, CV_8UC3, cv::Scalar(i)));
  SourceOptions o;
  o.fps = 10;
  o.paced = true;
  auto src = open_source("replay:" + dir.path().string(), o);
  ASSERT_TRUE(src.ok()) << src.error().message;
  Frame f;
  std::vector<std::chrono::nanoseconds> recorded;
  const auto t0 = monotonic_now();
  while ((*src)->next(std::chrono::seconds(1), f) == Grab::kFrame) recorded.push_back(f.t_driver);
  const auto took = monotonic_now() - t0;
  ASSERT_EQ(recorded.size(), 3u);
  EXPECT_EQ(recorded[1] - recorded[0], std::chrono::milliseconds(100));
  EXPECT_EQ(recorded[2] - recorded[1], std::chrono::milliseconds(100));
  EXPECT_GE(took, std::chrono::milliseconds(195));
}

}  // namespace
}  // namespace dfgap::camera
