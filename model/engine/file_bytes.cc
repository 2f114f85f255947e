#include "model/engine/file_bytes.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>

#include <cerrno>
#include <cstring>
#include <utility>

#include "common/unique_fd.h"

namespace dfgap::engine {

FileBytes::~FileBytes() { unmap(); }

void FileBytes::unmap() {
  if (mapped_ && size_ > 0) ::munmap(const_cast<std::byte*>(data_), size_);
  mapped_ = false;
}

FileBytes::FileBytes(FileBytes&& other) noexcept
    : data_(std::exchange(other.data_, nullptr)),
      size_(std::exchange(other.size_, 0)),
      mapped_(std::exchange(other.mapped_, false)),
      owned_(std::move(other.owned_)) {}

FileBytes& FileBytes::operator=(FileBytes&& other) noexcept {
  if (this != &other) {
    unmap();
    data_ = std::exchange(other.data_, nullptr);
    size_ = std::exchange(other.size_, 0);
    mapped_ = std::exchange(other.mapped_, false);
    owned_ = std::move(other.owned_);
  }
  return *this;
}

static Error system_error(int err) { return Error{std::string("cannot read: ") + std::strerror(err)}; }

Result<FileBytes> FileBytes::map(const std::string& path) {
  UniqueFd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
  if (!fd) return system_error(errno);
  struct stat st {};
  if (::fstat(fd.get(), &st) != 0) return system_error(errno);
  // open() succeeds on a directory; reading it is what fails (as Python's open reports).
  if (S_ISDIR(st.st_mode)) return system_error(EISDIR);
  if (!S_ISREG(st.st_mode)) return Error{"cannot read: not a regular file"};
  FileBytes out;
  out.size_ = static_cast<size_t>(st.st_size);
  if (out.size_ == 0) return out;  // mmap refuses zero bytes; the caller reports "truncated"
  void* p = ::mmap(nullptr, out.size_, PROT_READ, MAP_PRIVATE, fd.get(), 0);
  if (p == MAP_FAILED) return system_error(errno);
  out.data_ = static_cast<const std::byte*>(p);
  out.mapped_ = true;
  return out;  // the mapping outlives the descriptor, which closes here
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
