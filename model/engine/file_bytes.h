#pragma once
// The bytes of an opened model file, read-only: either a private read-only mapping of the file
// (the board's case: the kernels read the weights straight from the page cache) or a 64-byte
// aligned copy of bytes handed in (tests and the fuzzer). Either way the start is 64-byte
// aligned, so every tensor the file places on a 64-byte offset is 64-byte aligned in memory.
#include <cstddef>
#include <span>
#include <string>

#include "common/result.h"
#include "model/engine/aligned_block.h"

namespace dfgap::engine {

class FileBytes {
 public:
  FileBytes() = default;
  ~FileBytes();
  FileBytes(FileBytes&& other) noexcept;
  FileBytes& operator=(FileBytes&& other) noexcept;
  FileBytes(const FileBytes&) = delete;
  FileBytes& operator=(const FileBytes&) = delete;

  // Errors are "cannot read: <system error>" (no path: the caller prefixes it).
  static Result<FileBytes> map(const std::string& path);
  static Result<FileBytes> copy(std::span<const std::byte> bytes);

  std::span<const std::byte> bytes() const { return {data_, size_}; }
  size_t size() const { return size_; }

 private:
  void unmap();

  const std::byte* data_ = nullptr;
  size_t size_ = 0;
  bool mapped_ = false;  // else owned_ holds the bytes
  AlignedBlock owned_;
};

}  // namespace dfgap::engine
