#include "hal/camera/recorder.h"

#include <errno.h>
#include <fcntl.h>
#include <sys/statvfs.h>
#include <sys/uio.h>
#include <time.h>

#include <cstring>
#include <string>

namespace dfgap::camera {
namespace {

std::string errno_text() { return std::strerror(errno); }

// Writes all of iov (short writes continue where they stopped).
bool write_all(int fd, iovec* iov, int count) {
  while (count > 0) {
    const ssize_t n = ::writev(fd, iov, count);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    size_t left = static_cast<size_t>(n);
    while (count > 0 && left >= iov->iov_len) {
      left -= iov->iov_len;
      ++iov;
      --count;
    }
    if (count > 0) {
      iov->iov_base = static_cast<uint8_t*>(iov->iov_base) + left;
      iov->iov_len -= left;
    }
  }
  return true;
}

int64_t realtime_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return int64_t{ts.tv_sec} * 1000000000 + ts.tv_nsec;
}

}  // namespace

Recorder::Recorder(const RecorderConfig& config) : config_(config) {}

Recorder::~Recorder() { (void)close(); }

Result<std::unique_ptr<Recorder>> Recorder::create(const RecorderConfig& config) {
  if (config.segment_bytes < kSegmentHeaderBytes + kRecordHeaderBytes)
    return Error{"recorder: segment_bytes " + std::to_string(config.segment_bytes) + " is too small"};
  std::error_code ec;
  std::filesystem::create_directories(config.dir, ec);
  if (ec) return Error{config.dir.string() + ": cannot create: " + ec.message()};
  std::unique_ptr<Recorder> r(new Recorder(config));
  r->dir_fd_.reset(::open(config.dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
  if (!r->dir_fd_) return Error{config.dir.string() + ": " + errno_text()};
  // A recording is continued: numbering goes on after the last segment; a segment left open by
  // a killed recorder is closed as it is (its torn tail is the reader's to skip).
  auto segments = list_segments(config.dir);
  if (!segments) return segments.error();
  for (const auto& path : *segments) {
    const auto index = static_cast<uint32_t>(segment_number(path));
    std::filesystem::path closed = path;
    if (path.string().ends_with(kOpenSuffix)) {
      closed = segment_path(config.dir, index, false);
      std::filesystem::rename(path, closed, ec);
      if (ec) return Error{path.string() + ": cannot close: " + ec.message()};
    }
    const uint64_t size = std::filesystem::file_size(closed, ec);
    if (ec) return Error{closed.string() + ": " + ec.message()};
    r->closed_.push_back({index, size});
    r->stats_.bytes += size;
    r->next_index_ = index + 1;
  }
  if (Status s = r->open_segment(); !s) return s.error();
  return r;
}

uint64_t Recorder::free_bytes() const {
  struct statvfs st {};
  if (::fstatvfs(dir_fd_.get(), &st) != 0) return UINT64_MAX;  // unknown: the max_bytes bound still holds
  return uint64_t{st.f_bavail} * st.f_frsize;
}

Status Recorder::make_room(uint64_t record_bytes) {
  while (stats_.bytes + record_bytes > config_.max_bytes || free_bytes() < config_.min_free_bytes + record_bytes) {
    if (closed_.empty())
      return Error{config_.dir.string() + ": recording full (" + std::to_string(stats_.bytes) +
                   " bytes, bound " + std::to_string(config_.max_bytes) + ", " + std::to_string(free_bytes()) +
                   " free) and no closed segment left to delete"};
    const Segment oldest = closed_.front();
    closed_.pop_front();
    const auto path = segment_path(config_.dir, oldest.index, false);
    if (::unlink(path.c_str()) != 0 && errno != ENOENT) return Error{path.string() + ": cannot delete: " + errno_text()};
    stats_.bytes -= oldest.bytes;
    ++stats_.segments_deleted;
  }
  return Status::Ok();
}

Status Recorder::open_segment() {
  if (Status s = make_room(kSegmentHeaderBytes); !s) return s;
  const auto path = segment_path(config_.dir, next_index_, true);
  fd_.reset(::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644));
  if (!fd_) return Error{path.string() + ": cannot create: " + errno_text()};
  std::array<uint8_t, kSegmentHeaderBytes> header{};
  encode_segment_header({next_index_, realtime_ns()}, header);
  iovec iov{header.data(), header.size()};
  if (!write_all(fd_.get(), &iov, 1)) return Error{path.string() + ": write failed: " + errno_text()};
  open_bytes_ = kSegmentHeaderBytes;
  open_frames_ = 0;
  stats_.bytes += kSegmentHeaderBytes;
  ::fsync(dir_fd_.get());  // the new name is on disk before frames go into it
  return Status::Ok();
}

Status Recorder::close_segment() {
  if (!fd_) return Status::Ok();
  const auto open_path = segment_path(config_.dir, next_index_, true);
  const auto closed_path = segment_path(config_.dir, next_index_, false);
  if (::fdatasync(fd_.get()) != 0) return Error{open_path.string() + ": fdatasync: " + errno_text()};
  fd_.reset();
  if (::rename(open_path.c_str(), closed_path.c_str()) != 0)
    return Error{open_path.string() + ": cannot close: " + errno_text()};
  ::fsync(dir_fd_.get());
  closed_.push_back({next_index_, open_bytes_});
  ++stats_.segments_closed;
  ++next_index_;
  return Status::Ok();
}

Status Recorder::write(const Frame& frame) {
  if (!fd_) return Error{config_.dir.string() + ": recorder is closed"};
  const uint64_t record_bytes = kRecordHeaderBytes + frame.data.size();
  if (open_frames_ > 0 && open_bytes_ + record_bytes > config_.segment_bytes) {
    if (Status s = close_segment(); !s) return s;
    if (Status s = open_segment(); !s) return s;
  }
  if (Status s = make_room(record_bytes); !s) return s;
  encode_record_header(record_header_for(frame), header_);
  iovec iov[2] = {{header_.data(), header_.size()},
                  {const_cast<uint8_t*>(frame.data.data()), frame.data.size()}};
  if (!write_all(fd_.get(), iov, 2))
    return Error{segment_path(config_.dir, next_index_, true).string() + ": write failed at offset " +
                 std::to_string(open_bytes_) + ": " + errno_text()};
  if (config_.sync_every_frame) ::fdatasync(fd_.get());
  open_bytes_ += record_bytes;
  ++open_frames_;
  stats_.bytes += record_bytes;
  ++stats_.frames;
  return Status::Ok();
}

Status Recorder::close() { return close_segment(); }

}  // namespace dfgap::camera
