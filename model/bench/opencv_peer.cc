#include "model/bench/opencv_peer.h"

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

}  // namespace dfgap::bench
