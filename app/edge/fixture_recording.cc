#include "app/edge/fixture_recording.h"

#include <algorithm>
#include <chrono>
#include <span>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "hal/camera/recorder.h"

namespace dfgap::edge {

Result<FixtureRecording> write_fixture_recording(const std::filesystem::path& source_dir,
                                                 const std::filesystem::path& dir, int64_t frame_interval_us) {
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
  camera::RecorderConfig rc;
  rc.dir = dir;
  rc.min_free_bytes = 0;
  auto rec = camera::Recorder::create(rc);
  if (!rec) return rec.error();
  FixtureRecording out{dir};
  for (const char* split : {"test-seen", "test-unseen"}) {
    const auto folder = source_dir / "tests/fixtures/tiny" / split / "rgb";
    std::vector<std::filesystem::path> images;
    for (const auto& e : std::filesystem::directory_iterator(folder, ec)) images.push_back(e.path());
    if (ec) return Error{"the shipped views " + folder.string() + ": " + ec.message()};
    std::sort(images.begin(), images.end());
    for (const auto& p : images) {
      const cv::Mat bgr = cv::imread(p.string(), cv::IMREAD_COLOR);
      if (bgr.empty()) return Error{"cannot read the view " + p.string()};
      cv::Mat rgb;
      cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
      camera::Frame f;
      f.format = camera::packed_format(uint32_t(rgb.cols), uint32_t(rgb.rows), camera::PixelFormat::kRGB24);
      f.data = std::span<const uint8_t>(rgb.data, rgb.total() * 3);
      f.sequence = uint64_t(out.frames);
      f.t_monotonic = f.t_driver = std::chrono::microseconds(frame_interval_us * out.frames);
      if (Status s = (*rec)->write(f); !s) return s.error();
      out.width = rgb.cols;
      out.height = rgb.rows;
      ++out.frames;
    }
  }
  if (out.frames == 0) return Error{"no views under " + (source_dir / "tests/fixtures/tiny").string()};
  if (Status s = (*rec)->close(); !s) return s.error();
  return out;
}

}  // namespace dfgap::edge
