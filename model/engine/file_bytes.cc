#include "model/engine/file_bytes.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <utility>

#include "common/unique_fd.h"

namespace dfgap::engine {

FileBytes::FileBytes(FileBytes&& other) noexcept
    : data_(std::exchange(other.data_, nullptr)),
      size_(std::exchange(other.size_, 0)),
      owned_(std::move(other.owned_)) {}

FileBytes& FileBytes::operator=(FileBytes&& other) noexcept {
  if (this != &other) {
    data_ = std::exchange(other.data_, nullptr);
    size_ = std::exchange(other.size_, 0);
    owned_ = std::move(other.owned_);
  }
  return *this;
}

static Error system_error(int err) { return Error{std::string("cannot read: ") + std::strerror(err)}; }

Result<FileBytes> FileBytes::read(const std::string& path) {
  UniqueFd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
  if (!fd) return system_error(errno);
  struct stat st {};
  if (::fstat(fd.get(), &st) != 0) return system_error(errno);
  // open() succeeds on a directory; reading it is what fails (as Python's open reports).
  if (S_ISDIR(st.st_mode)) return system_error(EISDIR);
  if (!S_ISREG(st.st_mode)) return Error{"cannot read: not a regular file"};
  FileBytes out;
  const size_t size = static_cast<size_t>(st.st_size);
  out.owned_ = AlignedBlock::allocate(size);
  if (size > 0 && out.owned_.data() == nullptr) return system_error(ENOMEM);
  auto* dst = reinterpret_cast<char*>(out.owned_.data());
  size_t have = 0;
  while (have < size) {
    const ssize_t got = ::read(fd.get(), dst + have, size - have);
    if (got < 0 && errno == EINTR) continue;
    if (got < 0) return system_error(errno);
    if (got == 0) break;
    have += static_cast<size_t>(got);
  }
  // Written to while read: neither the old bytes nor the new ones, whole.
  char extra = 0;
  if (have != size || ::read(fd.get(), &extra, 1) != 0)
    return Error{"cannot read: the file changed size while it was read (" + std::to_string(size) + " bytes at open)"};
  out.data_ = out.owned_.data();
  out.size_ = size;
  return out;
}

Result<FileBytes> FileBytes::copy(std::span<const std::byte> bytes) {
  FileBytes out;
  out.owned_ = AlignedBlock::allocate(bytes.size());
  if (!bytes.empty() && out.owned_.data() == nullptr) return system_error(ENOMEM);
  if (!bytes.empty()) std::memcpy(out.owned_.data(), bytes.data(), bytes.size());
  out.data_ = out.owned_.data();
  out.size_ = bytes.size();
  return out;
}

}  // namespace dfgap::engine
