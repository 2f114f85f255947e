#include "model/bench/opencv_peer.h"

#include <algorithm>
#include <cmath>

namespace dfgap::bench {

Result<OpencvNet> OpencvNet::load(const std::string& onnx_path, const FrameTensor& input) {
  OpencvNet n;
  try {
    n.net_ = cv::dnn::readNetFromONNX(onnx_path);
    n.net_.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
    n.net_.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
    n.output_names_ = n.net_.getUnconnectedOutLayersNames();
  } catch (const cv::Exception& e) {
    return Error{onnx_path + ": OpenCV DNN: " + e.what()};
  }
  const std::vector<int> dims(input.shape.begin(), input.shape.end());
  // A copy the net reads; input.values stays the caller's.
  n.input_ = cv::Mat(static_cast<int>(dims.size()), dims.data(), CV_32F, const_cast<float*>(input.values.data())).clone();
  return n;
}

Status OpencvNet::run() {
  try {
    net_.setInput(input_);
    net_.forward(outputs_, output_names_);
  } catch (const cv::Exception& e) {
    return Error{std::string("OpenCV DNN forward: ") + e.what()};
  }
  return Status::Ok();
}

std::optional<double> max_relative_error(const cv::Mat& a, const engine::Tensor& b) {
  if (a.dims != 4 || b.shape.rank != 4 || a.type() != CV_32F || a.size[0] != 1 || b.shape[0] != 1 ||
      a.size[1] != b.shape[3] || a.size[2] != b.shape[1] || a.size[3] != b.shape[2] || !a.isContinuous())
    return std::nullopt;
  const int64_t c = b.shape[3], hw = b.shape[1] * b.shape[2];
  const float* x = a.ptr<float>();
  const float* y = b.as<const float>();
  double diff = 0, ref = 0;
  for (int64_t ch = 0; ch < c; ++ch)
    for (int64_t i = 0; i < hw; ++i) {
      const double want = y[i * c + ch];
      diff = std::max(diff, std::abs(static_cast<double>(x[ch * hw + i]) - want));
      ref = std::max(ref, std::abs(want));
    }
  return ref > 0 ? diff / ref : diff;
}

}  // namespace dfgap::bench
