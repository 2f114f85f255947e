#pragma once
// The benchmark's frame: the same input every peer reads (written by torch_peer.py frame): the
// network image and one part's crop, float32 NCHW raw files described by DIR/frame.json.
#include <cstdint>
#include <string>
#include <vector>

#include "common/result.h"
#include "model/engine/tensor.h"

namespace dfgap::bench {

struct FrameTensor {
  std::vector<int64_t> shape;  // NCHW
  std::vector<float> values;
};

struct BenchFrame {
  std::string source;  // what the frame is (the view it came from), from frame.json
  FrameTensor image;   // [1, 3, S, S] RGB in [0, 1]
  FrameTensor crop;    // [1, 3, C, C] normalised
  FrameTensor geometry;  // [1, 4]: crop.CropBox.geometry
  int part_class = 0;    // 0..8
  int view_height = 0, view_width = 0;  // the view's size, where the part masks are pasted
};

Result<BenchFrame> read_frame(const std::string& dir);

// NCHW [1, C, H, W] into the graph's NHWC input [1.., H, W, C] (its first row); false if the
// shapes differ.
bool copy_nchw_to_nhwc(const FrameTensor& from, const engine::Tensor& to);

}  // namespace dfgap::bench
