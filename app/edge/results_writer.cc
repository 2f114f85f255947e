#include "app/edge/results_writer.h"

#include <cerrno>
#include <cstring>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "eval/overlay.h"
#include "eval/prediction.h"

namespace dfgap::edge {
namespace {

PredictedPart predicted(const FrameResult& r, int i) {
  const PartResult& p = r.parts[size_t(i)];
  PredictedPart out;
  out.cls = static_cast<PartClass>(p.part_class);
  out.score = p.score;
  // const_cast: rle_encode only reads the mask.
  out.mask = rle_encode(cv::Mat(r.height, r.width, CV_8U, const_cast<uint8_t*>(r.mask(i))));
  if (p.has_pose) {
    PartPose pose;
    for (int row = 0; row < 3; ++row)
      for (int col = 0; col < 3; ++col) pose.R(row, col) = p.rotation[size_t(3 * row + col)];
    pose.t = Eigen::Vector3d(p.translation[0], p.translation[1], p.translation[2]);
    out.pose = pose;
    out.uncertainty = {{"rotation_deg", double(p.sigma_rotation_deg)}, {"translation_m", double(p.sigma_translation_m)}};
  }
  return out;
}

}  // namespace

std::string prediction_line(const std::string& name, const FrameResult& r) {
  ViewPrediction v;
  v.name = name;
  for (int i = 0; i < r.count; ++i) v.parts.push_back(predicted(r, i));
  return prediction_to_json(v).dump();
}

Result<std::unique_ptr<ResultsWriter>> ResultsWriter::open(const std::filesystem::path& path) {
  std::error_code ec;
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path(), ec);
  const std::string tmp = path.string() + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) return Error{tmp + ": " + std::strerror(errno)};
  return std::unique_ptr<ResultsWriter>(new ResultsWriter(path, f));
}

ResultsWriter::~ResultsWriter() {
  if (file_) std::fclose(file_);
}

Status ResultsWriter::write(const std::string& name, const FrameResult& r) {
  const std::string line = prediction_line(name, r) + "\n";
  if (std::fwrite(line.data(), 1, line.size(), file_) != line.size())
    return Error{path_.string() + ".tmp: " + std::strerror(errno)};
  return Status::Ok();
}

Status ResultsWriter::close() {
  if (!file_) return Status::Ok();
  const bool ok = std::fflush(file_) == 0;
  std::fclose(file_);
  file_ = nullptr;
  if (!ok) return Error{path_.string() + ".tmp: " + std::strerror(errno)};
  std::error_code ec;
  std::filesystem::rename(path_.string() + ".tmp", path_, ec);
  if (ec) return Error{path_.string() + ": " + ec.message()};
  return Status::Ok();
}

Status write_overlay(const std::filesystem::path& dir, const std::string& name, const FrameResult& r,
                     const std::optional<std::array<double, 4>>& intrinsics) {
  cv::Mat rgb = cv::Mat(r.height, r.width, CV_8UC3, const_cast<uint8_t*>(r.rgb.data())).clone();
  CameraModel cam;
  cam.width = r.width;
  cam.height = r.height;
  if (intrinsics) {
    const auto& k = *intrinsics;
    cam.K << k[0], 0, k[2], 0, k[1], k[3], 0, 0, 1;
  }
  std::vector<OverlayPart> parts;
  for (int i = 0; i < r.count; ++i) {
    const PredictedPart p = predicted(r, i);
    OverlayPart o;
    o.cls = p.cls;
    o.score = static_cast<float>(p.score);
    o.mask = cv::Mat(r.height, r.width, CV_8U, const_cast<uint8_t*>(r.mask(i)));
    if (intrinsics) o.pose = p.pose;
    parts.push_back(std::move(o));
  }
  draw_overlay(rgb, cam, parts);
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  const std::filesystem::path out = dir / (name + ".png");
  if (!cv::imwrite(out.string(), bgr)) return Error{out.string() + ": cannot write the overlay"};
  return Status::Ok();
}

}  // namespace dfgap::edge
