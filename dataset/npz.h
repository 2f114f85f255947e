#pragma once
// NumPy .npz archives (a zip of .npy arrays), the container GAPartNet uses for depth and
// segmentation maps. Read and written here so C++ and numpy (np.load) share one format with no
// pickle. Only little-endian C-order arrays are accepted; anything else is refused by name.
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "common/result.h"

namespace dfgap {

struct NpyArray {
  std::string descr;  // numpy dtype string: "<f4", "<i4", "<i8", "<f8", "|u1", "<u2"
  std::vector<int64_t> shape;
  std::vector<uint8_t> data;  // C order, little endian
  size_t item_size() const;
  int64_t element_count() const;
};

Result<std::map<std::string, NpyArray>> read_npz(const std::filesystem::path& path);

// Arrays are stored under "<key>.npy"; deflate when compress is true. The archive's timestamps
// are fixed so the same arrays give the same bytes. libzip writes a temporary file and renames it
// into place on close (its ZIP_ER_TMPOPEN / ZIP_ER_RENAME errors), so no partial .npz appears.
Status write_npz(const std::filesystem::path& path,
                 const std::vector<std::pair<std::string, NpyArray>>& arrays, bool compress = true);

// A 2-D matrix (H x W) or H x W x C image as an array, and back. cv_type is CV_32F, CV_32S,
// CV_8U (with channels); int64 and float64 arrays are narrowed to int32 / float32 on the way in
// since that is what real GAPartNet renders are read as.
NpyArray npy_from_mat(const cv::Mat& m);
Result<cv::Mat> mat_from_npy(const NpyArray& a, int cv_depth, const std::string& what);

// Reads one H x W array `key` from an .npz and checks its shape against (rows, cols) when given.
Result<cv::Mat> read_npz_map(const std::filesystem::path& path, const std::string& key,
                             int cv_depth, int rows = -1, int cols = -1);

}  // namespace dfgap
