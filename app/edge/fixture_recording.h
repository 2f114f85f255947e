#pragma once
// The shipped views (tests/fixtures/tiny: test-seen, then test-unseen) as one raw RGB24 recording:
// the loop's input wherever heap calls are counted or the loop is timed, since PNG frames are
// decoded by OpenCV, which allocates per image. For the benches and tests, not the product.
#include <cstdint>
#include <filesystem>

#include "common/result.h"

namespace dfgap::edge {

struct FixtureRecording {
  std::filesystem::path dir;
  int width = 0, height = 0;  // of the last view (the shipped views share one size)
  int frames = 0;
};

// Writes the recording into dir (emptied first), one frame every frame_interval_us.
// Error: the views cannot be listed or read, or the recorder failed.
Result<FixtureRecording> write_fixture_recording(const std::filesystem::path& source_dir,
                                                 const std::filesystem::path& dir, int64_t frame_interval_us);

}  // namespace dfgap::edge
