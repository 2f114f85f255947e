#include "quantize/calibration_frames.h"

#include <chrono>
#include <fstream>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "hal/camera/replay_source.h"
#include "hal/camera/rgb_conversion.h"

namespace dfgap::quantize {

std::vector<float> network_input(const unsigned char* rgb, int width, int height, int image_size) {
  const cv::Mat src(height, width, CV_8UC3, const_cast<unsigned char*>(rgb));
  cv::Mat small;
  cv::resize(src, small, cv::Size(image_size, image_size), 0, 0, cv::INTER_AREA);
  std::vector<float> out(static_cast<size_t>(image_size) * image_size * 3);
  for (int y = 0; y < image_size; ++y) {
    const unsigned char* row = small.ptr<unsigned char>(y);
    for (int i = 0; i < image_size * 3; ++i)
      out[static_cast<size_t>(y) * image_size * 3 + i] = static_cast<float>(row[i]) / 255.0f;
  }
  return out;
}

namespace {

Result<std::vector<RgbFrame>> from_split(const std::filesystem::path& split, size_t max_frames) {
  std::ifstream index(split / "index.txt");
  std::vector<RgbFrame> frames;
  for (std::string view; frames.size() < max_frames && std::getline(index, view);) {
    if (view.empty()) continue;
    const std::filesystem::path png = split / "rgb" / (view + ".png");
    cv::Mat bgr = cv::imread(png.string(), cv::IMREAD_COLOR);
    if (bgr.empty()) return Error{png.string() + ": cannot read the view's image"};
    cv::Mat rgb;
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    frames.push_back({rgb.cols, rgb.rows, std::vector<unsigned char>(rgb.data, rgb.data + rgb.total() * 3)});
  }
  return frames;
}

Result<std::vector<RgbFrame>> from_replay(const std::filesystem::path& path, size_t max_frames) {
  camera::ReplayConfig config;
  config.path = path;
  Result<std::unique_ptr<camera::ReplaySource>> source = camera::ReplaySource::open(config);
  if (!source) return source.error();
  Result<std::unique_ptr<camera::RgbConverter>> convert = camera::RgbConverter::create();
  if (!convert) return convert.error();
  const camera::FrameFormat format = (*source)->format();
  std::vector<RgbFrame> frames;
  while (frames.size() < max_frames) {
    camera::Frame frame;
    const camera::Grab g = (*source)->next(std::chrono::milliseconds(1000), frame);
    if (g != camera::Grab::kFrame) break;
    RgbFrame f{static_cast<int>(format.width), static_cast<int>(format.height),
               std::vector<unsigned char>(camera::rgb_bytes(format))};
    if (Status s = (*convert)->convert(frame, f.rgb); !s) return with_context(path.string(), s.error());
    frames.push_back(std::move(f));
  }
  return frames;
}

}  // namespace

bool is_dataset_split(const std::filesystem::path& path) { return std::filesystem::exists(path / "index.txt"); }

Result<std::vector<RgbFrame>> load_calibration_rgb(const std::filesystem::path& path, size_t max_frames) {
  Result<std::vector<RgbFrame>> frames = is_dataset_split(path) ? from_split(path, max_frames) : from_replay(path, max_frames);
  if (!frames) return frames;
  if (frames->empty()) return Error{path.string() + ": no calibration frame"};
  return frames;
}

Result<std::vector<std::vector<float>>> load_calibration_frames(const std::filesystem::path& path, int image_size,
                                                                size_t max_frames) {
  Result<std::vector<RgbFrame>> rgb = load_calibration_rgb(path, max_frames);
  if (!rgb) return rgb.error();
  std::vector<std::vector<float>> frames;
  for (const RgbFrame& f : *rgb) frames.push_back(network_input(f.rgb.data(), f.width, f.height, image_size));
  return frames;
}

}  // namespace dfgap::quantize
