#pragma once
// The bytes of an opened model file, read-only: a 64-byte aligned copy of the file read whole, or
// of bytes handed in (tests and the fuzzer). Read, not mapped: a mapping would follow the file, so
// an update copied over it in place could change the weights after they were validated, or fault
// (SIGBUS) once it is truncated. The start is 64-byte aligned, so every tensor the file places on
// a 64-byte offset is 64-byte aligned in memory.
#include <cstddef>
#include <span>
#include <string>

#include "common/result.h"
#include "model/engine/aligned_block.h"

namespace dfgap::engine {

class FileBytes {
 public:
  FileBytes() = default;
  FileBytes(FileBytes&& other) noexcept;
  FileBytes& operator=(FileBytes&& other) noexcept;
  FileBytes(const FileBytes&) = delete;
  FileBytes& operator=(const FileBytes&) = delete;

  // Errors are "cannot read: <system error>", or the file changed size while it was read (no
  // path: the caller prefixes it).
  static Result<FileBytes> read(const std::string& path);
  static Result<FileBytes> copy(std::span<const std::byte> bytes);

  std::span<const std::byte> bytes() const { return {data_, size_}; }
  size_t size() const { return size_; }

 private:
  const std::byte* data_ = nullptr;
  size_t size_ = 0;
  AlignedBlock owned_;
};

}  // namespace dfgap::engine
