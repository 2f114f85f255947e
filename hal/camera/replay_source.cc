#include "hal/camera/replay_source.h"

#include <errno.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <thread>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/crc32.h"

namespace dfgap::camera {
namespace {

// Reads exactly n bytes at offset; returns how many it got (short at the end of the file).
size_t read_at(int fd, uint8_t* out, size_t n, uint64_t offset) {
  size_t got = 0;
  while (got < n) {
    const ssize_t r = ::pread(fd, out + got, n - got, static_cast<off_t>(offset + got));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) break;
    got += static_cast<size_t>(r);
  }
  return got;
}

bool is_image(const std::filesystem::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg";
}

std::string size_text(uint32_t w, uint32_t h) { return std::to_string(w) + "x" + std::to_string(h); }

}  // namespace

ReplaySource::ReplaySource(const ReplayConfig& config) : config_(config) {
  if (!config_.log) config_.log = stderr_log();
}

void ReplaySource::report(const std::string& line) {
  ++stats_.rejected;
  config_.log(line);
}

std::string ReplaySource::description() const {
  return (images_ ? "images " : "recording ") + config_.path.string();
}

std::string ReplaySource::image_name(uint64_t sequence) const {
  if (!images_ || sequence >= paths_.size()) return "";
  return paths_[size_t(sequence)].stem().string();
}

Result<std::unique_ptr<ReplaySource>> ReplaySource::open(const ReplayConfig& config) {
  std::unique_ptr<ReplaySource> src(new ReplaySource(config));
  std::error_code ec;
  const auto& path = config.path;
  if (std::filesystem::is_regular_file(path, ec)) {
    if (segment_number(path) < 0) return Error{path.string() + ": not a segment file (NNNNNNNN.dfseg)"};
    if (Status s = src->index_recording({path}); !s) return s.error();
    return src;
  }
  if (!std::filesystem::is_directory(path, ec)) return Error{path.string() + ": no such recording or directory"};
  auto segments = list_segments(path);
  if (!segments) return segments.error();
  if (!segments->empty()) {
    if (Status s = src->index_recording(*segments); !s) return s.error();
    return src;
  }
  std::vector<std::filesystem::path> images;
  for (auto it = std::filesystem::directory_iterator(path, ec); !ec && it != std::filesystem::directory_iterator();
       it.increment(ec))
    if (it->is_regular_file() && is_image(it->path())) images.push_back(it->path());
  if (ec) return Error{path.string() + ": " + ec.message()};
  if (images.empty()) return Error{path.string() + ": no segments (*.dfseg) and no PNG / JPEG images"};
  std::sort(images.begin(), images.end());
  if (Status s = src->index_images(images); !s) return s.error();
  return src;
}

Status ReplaySource::index_recording(const std::vector<std::filesystem::path>& segments) {
  for (const auto& p : segments) {
    UniqueFd fd(::open(p.c_str(), O_RDONLY | O_CLOEXEC));
    if (!fd) {
      report(p.string() + ": cannot open: " + std::strerror(errno) + "; skipped");
      continue;
    }
    paths_.push_back(p);
    fds_.push_back(std::move(fd));
    index_segment(static_cast<uint32_t>(paths_.size() - 1));
  }
  if (entries_.empty()) return Error{config_.path.string() + ": no readable frame in the recording"};
  const RecordHeader& first = entries_.front().header;
  auto pf = format_from_fourcc(first.fourcc);
  if (!pf) return Error{config_.path.string() + ": " + pf.error().message};  // decode_record_header refuses these
  format_ = packed_format(first.width, first.height, *pf);
  if (!is_compressed(format_.pixel_format)) {
    format_.stride = first.stride;
    format_.bytes = image_bytes(format_);
  }
  // The frames of a source share one geometry: others are reported and dropped from the index.
  size_t largest = 0;
  std::vector<Entry> kept;
  kept.reserve(entries_.size());
  for (const Entry& e : entries_) {
    const RecordHeader& h = e.header;
    if (h.width != first.width || h.height != first.height || h.fourcc != first.fourcc || h.stride != first.stride) {
      report(paths_[e.file].string() + ": offset " + std::to_string(e.offset) + ": frame " +
             std::to_string(h.sequence) + " is " + size_text(h.width, h.height) + " " + fourcc_name(h.fourcc) +
             ", the recording's is " + size_text(first.width, first.height) + " " + fourcc_name(first.fourcc) +
             "; skipped");
      continue;
    }
    largest = std::max<size_t>(largest, h.payload_bytes);
    kept.push_back(e);
  }
  entries_ = std::move(kept);
  buffer_.resize(largest);
  return Status::Ok();
}

// Walks one segment's record headers. A bad record header is resynchronised on the next record
// magic with a good header CRC, so one corrupted byte costs one frame, not the rest of the file.
void ReplaySource::index_segment(uint32_t file_index) {
  const int fd = fds_[file_index].get();
  const std::string& name = paths_[file_index].string();
  std::array<uint8_t, kSegmentHeaderBytes> sh{};
  if (read_at(fd, sh.data(), sh.size(), 0) != sh.size()) {
    report(name + ": offset 0: truncated segment header; segment skipped");
    return;
  }
  auto segment = decode_segment_header(sh);
  if (!segment) {
    report(name + ": offset 0: " + segment.error().message + "; segment skipped");
    return;
  }
  if (const int64_t named = segment_number(paths_[file_index]); named != int64_t{segment->index}) {
    report(name + ": offset 0: the header says segment " + std::to_string(segment->index) +
           ", the file name " + std::to_string(named) + "; segment skipped");
    return;
  }
  struct stat st {};
  ::fstat(fd, &st);
  const auto file_bytes = static_cast<uint64_t>(st.st_size);
  uint64_t offset = kSegmentHeaderBytes;
  std::array<uint8_t, kRecordHeaderBytes> rh{};
  std::vector<uint8_t> window;
  while (offset < file_bytes) {
    const size_t got = read_at(fd, rh.data(), rh.size(), offset);
    if (got < rh.size()) {
      report(name + ": offset " + std::to_string(offset) + ": truncated frame record (header " +
             std::to_string(got) + " of " + std::to_string(rh.size()) + " bytes); skipped");
      return;
    }
    auto h = decode_record_header(rh);
    if (h) {
      if (offset + kRecordHeaderBytes + h->payload_bytes > file_bytes) {
        report(name + ": offset " + std::to_string(offset) + ": truncated frame " + std::to_string(h->sequence) +
               " (payload " + std::to_string(file_bytes - offset - kRecordHeaderBytes) + " of " +
               std::to_string(h->payload_bytes) + " bytes); skipped");
        return;
      }
      entries_.push_back({file_index, offset, *h});
      offset += kRecordHeaderBytes + h->payload_bytes;
      continue;
    }
    // Resynchronise: the next offset holding the record magic and a header whose CRC holds.
    const uint64_t bad = offset;
    uint64_t found = 0;
    window.resize(1 << 16);
    for (uint64_t at = offset + 1; at < file_bytes && found == 0; at += window.size() - kRecordMagic.size()) {
      const size_t n = read_at(fd, window.data(), window.size(), at);
      if (n < kRecordMagic.size()) break;
      for (size_t i = 0; i + kRecordMagic.size() <= n; ++i) {
        if (std::memcmp(window.data() + i, kRecordMagic.data(), kRecordMagic.size()) != 0) continue;
        if (read_at(fd, rh.data(), rh.size(), at + i) == rh.size() && decode_record_header(rh)) {
          found = at + i;
          break;
        }
      }
      if (n < window.size()) break;
    }
    report(name + ": offset " + std::to_string(bad) + ": " + h.error().message +
           (found ? "; skipped to the next record at offset " + std::to_string(found)
                  : "; no further record in the segment"));
    if (!found) return;
    offset = found;
  }
}

Status ReplaySource::index_images(const std::vector<std::filesystem::path>& images) {
  images_ = true;
  size_t largest = 0;
  for (const auto& p : images) {
    std::error_code ec;
    const auto size = std::filesystem::file_size(p, ec);
    if (ec) {
      report(p.string() + ": " + ec.message() + "; skipped");
      continue;
    }
    largest = std::max<size_t>(largest, size);
    paths_.push_back(p);
  }
  // The first image that decodes sets the geometry; the pools are sized for it.
  for (size_t i = 0; i < paths_.size() && format_.width == 0; ++i) {
    const cv::Mat m = cv::imread(paths_[i].string(), cv::IMREAD_COLOR);
    if (m.empty()) continue;
    format_ = packed_format(static_cast<uint32_t>(m.cols), static_cast<uint32_t>(m.rows), PixelFormat::kRGB24);
  }
  if (format_.width == 0) return Error{config_.path.string() + ": no decodable PNG / JPEG image"};
  buffer_.resize(largest);
  rgb_.resize(format_.bytes);
  const auto period = std::chrono::nanoseconds(static_cast<int64_t>(1e9 / std::max(config_.image_fps, 1e-3)));
  for (uint32_t i = 0; i < paths_.size(); ++i) {
    Entry e{i, 0, {}};
    e.header.sequence = i;
    e.header.t_monotonic_ns = e.header.t_driver_ns = (period * i).count();
    entries_.push_back(e);
  }
  return Status::Ok();
}

bool ReplaySource::read_entry(const Entry& e, Frame& frame) {
  const std::string& name = paths_[e.file].native();  // a reference: no copy per frame
  if (images_) {
    UniqueFd fd(::open(name.c_str(), O_RDONLY | O_CLOEXEC));
    struct stat st {};
    if (!fd || ::fstat(fd.get(), &st) != 0 || static_cast<size_t>(st.st_size) > buffer_.size()) {
      report(name + ": offset 0: cannot read (" + (fd ? "grew since the source opened" : std::strerror(errno)) +
             "); skipped");
      return false;
    }
    const size_t n = read_at(fd.get(), buffer_.data(), static_cast<size_t>(st.st_size), 0);
    // OpenCV's decoders allocate (offline replay only); a failed decode leaves a given output
    // untouched, so it decodes into a fresh matrix and is checked before the copy.
    const cv::Mat decoded = cv::imdecode(cv::Mat(1, static_cast<int>(n), CV_8UC1, buffer_.data()), cv::IMREAD_COLOR);
    if (decoded.empty()) {
      report(name + ": offset 0: not a decodable PNG / JPEG image; skipped");
      return false;
    }
    if (decoded.cols != static_cast<int>(format_.width) || decoded.rows != static_cast<int>(format_.height)) {
      report(name + ": image is " + size_text(static_cast<uint32_t>(decoded.cols), static_cast<uint32_t>(decoded.rows)) +
             ", the source's is " + size_text(format_.width, format_.height) + "; skipped");
      return false;
    }
    cv::Mat rgb(decoded.rows, decoded.cols, CV_8UC3, rgb_.data());
    cv::cvtColor(decoded, rgb, cv::COLOR_BGR2RGB);
    frame.data = {rgb_.data(), rgb_.size()};
  } else {
    const RecordHeader& h = e.header;
    const size_t n = read_at(fds_[e.file].get(), buffer_.data(), h.payload_bytes, e.offset + kRecordHeaderBytes);
    if (n != h.payload_bytes) {
      report(name + ": offset " + std::to_string(e.offset) + ": frame " + std::to_string(h.sequence) +
             " payload truncated since the index was built; skipped");
      return false;
    }
    const std::span<const uint8_t> payload(buffer_.data(), n);
    if (crc32_of(payload) != h.payload_crc) {
      report(name + ": offset " + std::to_string(e.offset) + ": frame " + std::to_string(h.sequence) +
             " payload CRC mismatch (corrupted); skipped");
      return false;
    }
    if (!is_compressed(format_.pixel_format) && n != image_bytes(format_)) {
      report(name + ": offset " + std::to_string(e.offset) + ": frame " + std::to_string(h.sequence) + " has " +
             std::to_string(n) + " bytes, a " + size_text(format_.width, format_.height) + " " +
             std::string(name_of(format_.pixel_format)) + " image " + std::to_string(image_bytes(format_)) +
             "; skipped");
      return false;
    }
    frame.data = payload;
  }
  frame.format = format_;
  frame.sequence = e.header.sequence;
  frame.t_monotonic = std::chrono::nanoseconds(e.header.t_monotonic_ns);
  frame.t_driver = std::chrono::nanoseconds(e.header.t_driver_ns);
  frame.buffer_index = 0;
  return true;
}

Grab ReplaySource::next(std::chrono::milliseconds timeout, Frame& frame) {
  const auto deadline = monotonic_now() + timeout;
  while (true) {
    if (cursor_ >= entries_.size()) {
      if (!config_.loop) return Grab::kEnd;
      cursor_ = 0;
      pace_started_ = false;
    }
    // A loop none of whose frames reads would go round for ever: it is a camera that sends nothing.
    if (failed_in_a_row_ >= entries_.size()) {
      if (!exhausted_reported_) {
        exhausted_reported_ = true;
        config_.log(config_.path.string() + ": none of the " + std::to_string(entries_.size()) +
                    " frames could be read in a whole pass; no more frames from this replay");
      }
      if (const auto left = deadline - monotonic_now(); left.count() > 0) std::this_thread::sleep_for(left);
      return Grab::kTimeout;
    }
    const Entry& e = entries_[cursor_];
    if (config_.paced) {
      const auto rec = std::chrono::nanoseconds(e.header.t_monotonic_ns);
      if (!pace_started_) {
        pace_started_ = true;
        pace_wall0_ = monotonic_now();
        pace_rec0_ = rec;
      }
      const auto due = pace_wall0_ + (rec - pace_rec0_);
      const auto now = monotonic_now();
      if (due > deadline) {
        std::this_thread::sleep_for(deadline - now);
        return Grab::kTimeout;
      }
      if (due > now) std::this_thread::sleep_for(due - now);
    }
    ++cursor_;
    if (read_entry(e, frame)) {
      failed_in_a_row_ = 0;
      ++stats_.delivered;
      return Grab::kFrame;
    }
    ++failed_in_a_row_;
    if (monotonic_now() >= deadline) return Grab::kTimeout;
  }
}

}  // namespace dfgap::camera
