#pragma once
// Helpers shared by the camera tests: a scratch directory removed at the end, frames with
// payloads derived from their sequence number (so a reader can check every byte), file edits.
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "hal/camera/frame.h"

namespace dfgap::camera::testing {

class ScratchDir {
 public:
  ScratchDir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "dfgap-camera-XXXXXX").string();
    path_ = ::mkdtemp(tmpl.data());
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

inline uint8_t pattern_byte(uint64_t sequence, size_t i) { return static_cast<uint8_t>(sequence * 31 + i * 7 + (i >> 9)); }

// A YUYV frame of w x h whose bytes follow pattern_byte; payload is its storage.
inline Frame pattern_frame(uint64_t sequence, uint32_t w, uint32_t h, std::vector<uint8_t>& payload) {
  const FrameFormat f = packed_format(w, h, PixelFormat::kYUYV);
  payload.resize(image_bytes(f));
  for (size_t i = 0; i < payload.size(); ++i) payload[i] = pattern_byte(sequence, i);
  Frame frame;
  frame.data = payload;
  frame.format = f;
  frame.sequence = sequence;
  frame.t_monotonic = std::chrono::milliseconds(1000 + 20 * sequence);
  frame.t_driver = std::chrono::milliseconds(500 + 20 * sequence);
  return frame;
}

inline bool matches_pattern(const Frame& frame) {
  for (size_t i = 0; i < frame.data.size(); ++i)
    if (frame.data[i] != pattern_byte(frame.sequence, i)) return false;
  return true;
}

inline void flip_byte(const std::filesystem::path& file, uint64_t offset) {
  std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
  f.seekg(static_cast<std::streamoff>(offset));
  char c = 0;
  f.read(&c, 1);
  c = static_cast<char>(c ^ 0x5a);
  f.seekp(static_cast<std::streamoff>(offset));
  f.write(&c, 1);
}

}  // namespace dfgap::camera::testing
