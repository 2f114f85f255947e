#pragma once
// The weights as the kernels read them, ready before the first frame: f32 and integer tensors
// used in place from the model file's read-only mapping; f16 tensors converted to f32 once, into
// one owned 64-byte aligned block; the PyTorch Conv2d weights named by the graph transposed
// from OIHW to OHWI into the same block (tensor.h's layout rule). Nothing here runs in the loop.
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "common/result.h"
#include "model/engine/aligned_block.h"
#include "model/engine/model_file.h"
#include "model/engine/tensor.h"

namespace dfgap::engine {

class WeightBlock {
 public:
  // Takes the file (the mapping must outlive the views). conv_weights_oihw: the names of the
  // rank-4 Conv2d weights to store as OHWI (the graph knows which tensors are convolutions;
  // the file does not). Errors name the file and the tensor.
  static Result<WeightBlock> load(ModelFile file, std::span<const std::string> conv_weights_oihw = {});

  // f16 tensors come back as f32; converted conv weights with their OHWI shape and quantization
  // axis. Views stay valid as long as this block, moves included.
  Result<Tensor> tensor(std::string_view name) const;
  const ModelFile& file() const { return file_; }
  size_t mapped_bytes() const { return mapped_bytes_; }  // read in place from the file
  size_t owned_bytes() const { return owned_.bytes(); }  // converted copies, one block

 private:
  ModelFile file_;
  AlignedBlock owned_;
  std::vector<Tensor> tensors_;  // parallel to file_.entries()
  size_t mapped_bytes_ = 0;
};

}  // namespace dfgap::engine
