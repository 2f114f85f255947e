#pragma once
// Files are written under "<path>.tmp" and renamed into place, so a reader (or a run killed
// mid-write) never sees a partial file under the final name.
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include "common/result.h"

namespace dfgap {

inline std::filesystem::path temporary_path_for(const std::filesystem::path& path) {
  return path.string() + ".tmp";
}

inline Status rename_into_place(const std::filesystem::path& tmp, const std::filesystem::path& path) {
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return Error{path.string() + ": rename failed: " + ec.message()};
  return Status::Ok();
}

inline Status write_file_atomically(const std::filesystem::path& path, std::string_view bytes) {
  const std::filesystem::path tmp = temporary_path_for(path);
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return Error{tmp.string() + ": cannot create"};
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out) return Error{tmp.string() + ": write failed"};
  }
  return rename_into_place(tmp, path);
}

}  // namespace dfgap
