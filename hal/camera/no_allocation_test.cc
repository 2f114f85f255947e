// The frame paths allocate nothing after warm-up: malloc, calloc and realloc are interposed for
// the whole process (OpenCV and libjpeg-turbo included) and counted around them.
#include <gtest/gtest.h>

#include <cstdlib>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>

#include "hal/camera/recorder.h"
#include "hal/camera/replay_source.h"
#include "hal/camera/rgb_conversion.h"
#include "common/malloc_counter.h"
#include "hal/camera/test_util.h"

namespace dfgap::camera {
namespace {

using malloc_counter::allocations_in;

#define SKIP_WITHOUT_COUNTER() \
  if (!malloc_counter::kAvailable) GTEST_SKIP() << "malloc is the sanitizer's here"

TEST(NoAllocation, InterpositionCounts) {
  SKIP_WITHOUT_COUNTER();
  EXPECT_GT(allocations_in([] { std::free(std::malloc(16)); }), 0);
}

TEST(NoAllocation, ConversionOfEveryCameraFormat) {
  SKIP_WITHOUT_COUNTER();
  // OpenCV's parallel loops run on TBB here, whose scheduler allocates now and then (a few
  // blocks in some calls): the frame path converts on the calling thread.
  cv::setNumThreads(0);
  auto conv = RgbConverter::create();
  ASSERT_TRUE(conv.ok());
  constexpr uint32_t w = 640, h = 480;
  std::vector<uint8_t> rgb(w * h * 3);
  std::vector<uint8_t> jpeg;
  ASSERT_TRUE(cv::imencode(".jpg", cv::Mat(h, w, CV_8UC3, cv::Scalar(10, 100, 200)), jpeg));
  for (PixelFormat pf : {PixelFormat::kYUYV, PixelFormat::kUYVY, PixelFormat::kNV12, PixelFormat::kRGB24,
                         PixelFormat::kBGR24, PixelFormat::kMJPEG}) {
    std::vector<uint8_t> bytes(std::max<size_t>(packed_format(w, h, pf).bytes, 1), 0x80);
    Frame f;
    f.format = packed_format(w, h, pf);
    f.data = pf == PixelFormat::kMJPEG ? std::span<const uint8_t>(jpeg) : std::span<const uint8_t>(bytes);
    ASSERT_TRUE((*conv)->convert(f, rgb).ok()) << name_of(pf);  // warm-up
    const long n = allocations_in([&] {
      for (int i = 0; i < 5; ++i) (void)(*conv)->convert(f, rgb);
    });
    if (pf == PixelFormat::kMJPEG) {
      // The one exception: libjpeg-turbo's memory manager takes its pools from malloc for every
      // image (9 blocks here, freed when it ends: 18 heap calls, mallocs and frees both
      // counted); the pixels still go straight into our buffer.
      EXPECT_LE(n, 5 * 2 * 12) << name_of(pf);
    } else {
      EXPECT_EQ(n, 0) << name_of(pf);
    }
  }
}

TEST(NoAllocation, RecorderWriteAndRecordingReplay) {
  SKIP_WITHOUT_COUNTER();
  testing::ScratchDir dir;
  RecorderConfig c;
  c.dir = dir.path();
  c.min_free_bytes = 0;
  auto rec = Recorder::create(c);
  ASSERT_TRUE(rec.ok());
  std::vector<uint8_t> payload;
  std::vector<Frame> frames;
  std::vector<std::vector<uint8_t>> payloads(20);
  for (uint64_t s = 0; s < 20; ++s) frames.push_back(testing::pattern_frame(s, 320, 240, payloads[s]));
  ASSERT_TRUE((*rec)->write(frames[0]).ok());
  EXPECT_EQ(allocations_in([&] {
              for (size_t i = 1; i < frames.size(); ++i) (void)(*rec)->write(frames[i]);
            }),
            0);
  ASSERT_TRUE((*rec)->close().ok());

  auto src = ReplaySource::open({dir.path()});
  ASSERT_TRUE(src.ok());
  Frame f;
  ASSERT_EQ((*src)->next(std::chrono::seconds(1), f), Grab::kFrame);
  int n = 1;
  EXPECT_EQ(allocations_in([&] {
              while ((*src)->next(std::chrono::seconds(1), f) == Grab::kFrame) ++n;
            }),
            0);
  EXPECT_EQ(n, 20);
}

}  // namespace
}  // namespace dfgap::camera
