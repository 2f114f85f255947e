#pragma once
// Writes frames and their metadata into a recording (recording_format.h, docs/recording.md).
// Each frame goes to the open segment in one writev; a full segment is flushed, renamed from
// .open to its closed name and the directory synced, so a kill -9 loses at most the frame being
// written (the reader skips the torn record). The recording is bounded: the oldest closed
// segments are deleted to stay under max_bytes and above the file system's min_free_bytes.
#include <array>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <memory>

#include "common/result.h"
#include "common/unique_fd.h"
#include "hal/camera/frame.h"
#include "hal/camera/recording_format.h"

namespace dfgap::camera {

struct RecorderConfig {
  std::filesystem::path dir;                  // created if missing; existing segments are kept
  uint64_t segment_bytes = 64ull << 20;       // a segment is closed once the next frame would pass this
  uint64_t max_bytes = 1ull << 30;            // the whole recording
  uint64_t min_free_bytes = 256ull << 20;     // left free on the file system
  bool sync_every_frame = false;              // fdatasync after each frame: for power loss, not for kill
};

struct RecorderStats {
  uint64_t frames = 0;
  uint64_t bytes = 0;              // in the recording now
  uint64_t segments_closed = 0;
  uint64_t segments_deleted = 0;   // oldest ones, to stay within the bounds
};

class Recorder {
 public:
  static Result<std::unique_ptr<Recorder>> create(const RecorderConfig& config);
  ~Recorder();  // closes the open segment
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  // Error: the disk is full past what deleting old segments frees, or a write failed.
  Status write(const Frame& frame);
  Status close();
  const RecorderStats& stats() const { return stats_; }

 private:
  struct Segment {
    uint32_t index;
    uint64_t bytes;
  };
  explicit Recorder(const RecorderConfig& config);
  Status open_segment();
  Status close_segment();
  Status make_room(uint64_t record_bytes);
  uint64_t free_bytes() const;

  RecorderConfig config_;
  UniqueFd dir_fd_;
  UniqueFd fd_;              // the open segment
  uint32_t next_index_ = 0;
  uint64_t open_bytes_ = 0;  // of the open segment
  uint64_t open_frames_ = 0;
  std::deque<Segment> closed_;
  std::array<uint8_t, kRecordHeaderBytes> header_{};
  RecorderStats stats_;
};

}  // namespace dfgap::camera
