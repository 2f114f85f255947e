#pragma once
// Frames from a recording (recording_format.h) or from a directory of PNG / JPEG images, paced
// by the recorded timestamps or as fast as possible. The recording is indexed at open (record
// headers only); bad input (a wrong segment header, a torn or corrupted record, a frame or image
// of another size than the first) is reported once with its file and offset and passed over.
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "common/result.h"
#include "common/unique_fd.h"
#include "hal/camera/frame_source.h"
#include "hal/camera/recording_format.h"

namespace dfgap::camera {

struct ReplayConfig {
  std::filesystem::path path;  // a recording directory, one segment file, or a directory of images
  bool paced = false;          // wait out the recorded intervals; else as fast as possible
  bool loop = false;           // start again at the end instead of kEnd; a whole pass without a
                               // readable frame is reported once, then every next() times out
  double image_fps = 30;       // the timestamps given to images (they carry none)
  LogFn log = stderr_log();
};

class ReplaySource : public FrameSource {
 public:
  // Error: nothing readable at path (no segment, no image, or not one good frame).
  static Result<std::unique_ptr<ReplaySource>> open(const ReplayConfig& config);

  FrameFormat format() const override { return format_; }
  Grab next(std::chrono::milliseconds timeout, Frame& frame) override;
  SourceStats stats() const override { return stats_; }
  std::string description() const override;
  size_t frame_count() const { return entries_.size(); }  // indexed, before payload checks
  // An image replay's file stem of the frame with this sequence (images are numbered from 0 in
  // file-name order); empty for a recording or an unknown sequence.
  std::string image_name(uint64_t sequence) const;

 private:
  struct Entry {
    uint32_t file;      // into files_
    uint64_t offset;    // of the record header (recordings) or 0 (images)
    RecordHeader header;
  };
  explicit ReplaySource(const ReplayConfig& config);
  Status index_recording(const std::vector<std::filesystem::path>& segments);
  void index_segment(uint32_t file_index);
  Status index_images(const std::vector<std::filesystem::path>& images);
  bool read_entry(const Entry& entry, Frame& frame);  // false: reported and skipped
  void report(const std::string& line);

  ReplayConfig config_;
  bool images_ = false;
  std::vector<std::filesystem::path> paths_;
  std::vector<UniqueFd> fds_;
  std::vector<Entry> entries_;
  FrameFormat format_;
  std::vector<uint8_t> buffer_;  // the pool: one payload (or image file) at a time
  std::vector<uint8_t> rgb_;     // its RGB copy, the frame's bytes (images only)
  size_t cursor_ = 0;
  size_t failed_in_a_row_ = 0;  // reads that failed since the last frame delivered
  bool exhausted_reported_ = false;
  bool pace_started_ = false;
  std::chrono::nanoseconds pace_wall0_{}, pace_rec0_{};
  SourceStats stats_;
};

}  // namespace dfgap::camera
