#include "dataset/npz.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

namespace dfgap {
namespace {

std::filesystem::path temp_path(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("dfgap_npz_" + std::to_string(::getpid()) + name);
}

TEST(Npz, RoundTripsFloatAndIntMaps) {
  cv::Mat depth(3, 4, CV_32F), seg(3, 4, CV_32S);
  for (int i = 0; i < 12; ++i) {
    depth.at<float>(i / 4, i % 4) = 0.5f * static_cast<float>(i);
    seg.at<int32_t>(i / 4, i % 4) = i - 2;
  }
  const auto p = temp_path("a.npz");
  ASSERT_TRUE(write_npz(p, {{"depth_map", npy_from_mat(depth)}, {"seg", npy_from_mat(seg)}}));
  auto d = read_npz_map(p, "depth_map", CV_32F, 3, 4);
  ASSERT_TRUE(d) << d.error().message;
  EXPECT_EQ(cv::norm(*d, depth, cv::NORM_INF), 0.0);
  auto s = read_npz_map(p, "seg", CV_32S);
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_EQ(cv::norm(*s, seg, cv::NORM_INF), 0.0);
  std::filesystem::remove(p);
}

TEST(Npz, SameArraysGiveSameBytes) {
  cv::Mat m = cv::Mat::ones(8, 8, CV_32S);
  const auto a = temp_path("x.npz"), b = temp_path("y.npz");
  ASSERT_TRUE(write_npz(a, {{"m", npy_from_mat(m)}}));
  ASSERT_TRUE(write_npz(b, {{"m", npy_from_mat(m)}}));
  auto slurp = [](const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  EXPECT_EQ(slurp(a), slurp(b));
  std::filesystem::remove(a);
  std::filesystem::remove(b);
}

TEST(Npz, RefusesTruncatedWrongShapeAndMissingKey) {
  cv::Mat m = cv::Mat::zeros(16, 16, CV_32F);
  const auto p = temp_path("t.npz");
  ASSERT_TRUE(write_npz(p, {{"depth_map", npy_from_mat(m)}}, false));
  auto wrong = read_npz_map(p, "depth_map", CV_32F, 8, 16);
  ASSERT_FALSE(wrong);
  EXPECT_NE(wrong.error().message.find("shape 16x16"), std::string::npos);
  auto missing = read_npz_map(p, "nope", CV_32F);
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("no array 'nope'"), std::string::npos);
  auto int_as_float = read_npz_map(p, "depth_map", CV_32S);
  ASSERT_FALSE(int_as_float);
  const auto size = std::filesystem::file_size(p);
  std::filesystem::resize_file(p, size / 2);
  auto trunc = read_npz(p);
  ASSERT_FALSE(trunc);
  EXPECT_NE(trunc.error().message.find(p.string()), std::string::npos);
  std::filesystem::remove(p);
  auto none = read_npz(p);
  ASSERT_FALSE(none);
}

}  // namespace
}  // namespace dfgap
