#pragma once
// OpenCV DNN 4.6 as an in-process peer: an ONNX graph read once by cv::dnn, run on its own CPU
// backend (cv::setNumThreads sets its threads), every output computed per forward.
#include <optional>
#include <string>
#include <vector>

#include <opencv2/dnn.hpp>

#include "common/result.h"
#include "model/bench/frame.h"

namespace dfgap::bench {

class OpencvNet {
 public:
  // Reads the graph; OpenCV's exceptions (a layer it lacks, a bad file) become the error.
  static Result<OpencvNet> load(const std::string& onnx_path, const FrameTensor& input);
  // One forward pass on the input given at load.
  Status run();
  const std::vector<cv::Mat>& outputs() const { return outputs_; }

 private:
  cv::dnn::Net net_;
  cv::Mat input_;
  std::vector<std::string> output_names_;
  std::vector<cv::Mat> outputs_;
};

// max |a - b| / max |b| between an NCHW output of OpenCV and the engine's NHWC tensor of the same
// map (b); none when the shapes differ. Shows that both sides of a ratio computed the same thing.
std::optional<double> max_relative_error(const cv::Mat& nchw, const engine::Tensor& nhwc);

}  // namespace dfgap::bench
