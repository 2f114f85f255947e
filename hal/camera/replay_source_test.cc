#include "hal/camera/replay_source.h"

#include <gtest/gtest.h>

#include <cstdlib>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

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

}  // namespace
}  // namespace dfgap::camera
