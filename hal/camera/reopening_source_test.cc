#include "hal/camera/reopening_source.h"

#include <atomic>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace dfgap::camera {
namespace {

using std::chrono::milliseconds;

// A camera that delivers `frames` frames and then reports itself lost; counts its instances.
class FakeCamera : public FrameSource {
 public:
  FakeCamera(int frames, std::atomic<int>& alive) : frames_(frames), alive_(alive) { ++alive_; }
  ~FakeCamera() override { --alive_; }
  FrameFormat format() const override { return packed_format(4, 2, PixelFormat::kRGB24); }
  Grab next(milliseconds, Frame& frame) override {
    if (delivered_ == frames_) return Grab::kLost;
    frame.data = pixels_;
    frame.format = format();
    frame.sequence = uint64_t(delivered_++);
    return Grab::kFrame;
  }
  SourceStats stats() const override {
    SourceStats s;
    s.delivered = uint64_t(delivered_);
    return s;
  }
  std::string description() const override { return "fake camera"; }

 private:
  const int frames_;
  std::atomic<int>& alive_;
  int delivered_ = 0;
  uint8_t pixels_[24] = {};
};

struct Harness {
  std::atomic<int> alive{0};
  int opens = 0, refusals = 2;  // the next `refusals` opens fail
  std::vector<std::string> lines;
  ReopeningConfig config() {
    ReopeningConfig c;
    c.open = [this]() -> Result<std::unique_ptr<FrameSource>> {
      ++opens;
      if (refusals > 0) {
        --refusals;
        return Error{"no such device"};
      }
      return std::unique_ptr<FrameSource>(new FakeCamera(3, alive));
    };
    c.name = "fake:0";
    c.format = packed_format(4, 2, PixelFormat::kRGB24);
    c.reopen_first = milliseconds(5);
    c.reopen_max = milliseconds(20);
    c.log = [this](const std::string& line) { lines.push_back(line); };
    return c;
  }
};

// Calls next() until it gives something other than a timeout, at most `tries` times.
Grab next_event(FrameSource& s, Frame& f, int tries = 200) {
  Grab g = Grab::kTimeout;
  for (int i = 0; i < tries && g == Grab::kTimeout; ++i) g = s.next(milliseconds(10), f);
  return g;
}

TEST(ReopeningSource, ACameraMissingAtStartIsReportedOnceThenOpenedWhenItComes) {
  Harness h;
  ReopeningSource s(h.config(), nullptr);
  EXPECT_EQ(s.format().width, 4u);
  EXPECT_EQ(s.description(), "fake:0 (not there)");
  Frame f;
  EXPECT_EQ(s.next(milliseconds(10), f), Grab::kLost);  // once
  EXPECT_EQ(next_event(s, f), Grab::kFrame);
  EXPECT_EQ(h.opens, 3);  // two refusals, then open
  EXPECT_EQ(s.description(), "fake camera");
  ASSERT_EQ(h.lines.size(), 2u);  // the same refusal said once, then the reopen
  EXPECT_EQ(h.lines[0], "fake:0: not open yet: no such device");
  EXPECT_EQ(h.lines[1], "fake:0: open again: fake camera");
  const SourceStats st = s.stats();
  EXPECT_EQ(st.lost, 1u);
  EXPECT_EQ(st.reopened, 1u);
}

TEST(ReopeningSource, ALostCameraIsClosedAndOpenedAfresh) {
  Harness h;
  h.refusals = 0;
  auto first = h.config().open();
  ASSERT_TRUE(first.ok());
  h.refusals = 3;
  ReopeningSource s(h.config(), std::move(*first));
  Frame f;
  for (int i = 0; i < 3; ++i) ASSERT_EQ(s.next(milliseconds(10), f), Grab::kFrame);
  EXPECT_EQ(s.next(milliseconds(10), f), Grab::kLost);
  EXPECT_EQ(h.alive, 0);  // closed at the loss, not kept half-dead
  EXPECT_EQ(next_event(s, f), Grab::kFrame);  // after three refusals
  EXPECT_EQ(h.alive, 1);
  EXPECT_EQ(f.sequence, 0u);  // a fresh camera
  for (int i = 0; i < 2; ++i) ASSERT_EQ(s.next(milliseconds(10), f), Grab::kFrame);
  EXPECT_EQ(s.next(milliseconds(10), f), Grab::kLost);  // and again
  EXPECT_EQ(next_event(s, f), Grab::kFrame);
  const SourceStats st = s.stats();
  EXPECT_EQ(st.lost, 2u);
  EXPECT_EQ(st.reopened, 2u);
  EXPECT_EQ(st.delivered, 7u);
}

TEST(ReopeningSource, WhileMissingNextWaitsOutItsTimeout) {
  Harness h;
  h.refusals = 1000000;
  ReopeningSource s(h.config(), nullptr);
  Frame f;
  ASSERT_EQ(s.next(milliseconds(10), f), Grab::kLost);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(s.next(milliseconds(100), f), Grab::kTimeout);
  const auto took = std::chrono::steady_clock::now() - t0;
  EXPECT_GE(took, milliseconds(95));   // not a spin
  EXPECT_LT(took, milliseconds(400));  // and not longer than asked
  EXPECT_LE(h.opens, 12);              // back-off: 5, 10, 20, 20 ... ms
}

}  // namespace
}  // namespace dfgap::camera
