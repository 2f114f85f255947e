#include "model/engine/weight_block.h"

#include <algorithm>
#include <cstring>
#include <utility>

#include "model/engine/half.h"
#include "model/engine/weight_layout.h"

namespace dfgap::engine {

Result<WeightBlock> WeightBlock::load(ModelFile file, std::span<const std::string> conv_weights_oihw) {
  const std::string& path = file.path();
  const auto entries = file.entries();
  std::vector<bool> transpose(entries.size(), false);
  for (const std::string& name : conv_weights_oihw) {
    const TensorEntry* e = file.find(name);
    if (e == nullptr) return Error{path + ": conv weight '" + name + "' is not in the file"};
    if (e->shape.rank != 4)
      return Error{path + ": conv weight '" + name + "' has " + std::to_string(e->shape.rank) +
                   " dimensions, not 4 (O, I, H, W)"};
    transpose[static_cast<size_t>(e - entries.data())] = true;
  }

  // One pass to size the block, one to fill it: a single allocation, sized at load.
  std::vector<size_t> offset(entries.size(), 0);
  size_t owned = 0, mapped = 0;
  for (size_t i = 0; i < entries.size(); ++i) {
    const TensorEntry& e = entries[i];
    if (e.dtype == DType::kF16 || transpose[i]) {
      offset[i] = owned;
      const size_t elem = e.dtype == DType::kF16 ? 4 : dtype_size(e.dtype);
      owned = align_up(owned + static_cast<size_t>(e.shape.elements()) * elem);
    } else {
      mapped += e.size;
    }
  }
  WeightBlock block;
  block.owned_ = AlignedBlock::allocate(owned);
  if (owned > 0 && block.owned_.data() == nullptr)
    return Error{path + ": cannot allocate " + std::to_string(owned) + " bytes for the converted weights"};
  block.mapped_bytes_ = mapped;
  block.tensors_.reserve(entries.size());
  for (size_t i = 0; i < entries.size(); ++i) {
    const TensorEntry& e = entries[i];
    auto view = file.view(e);
    if (!view) return view.error();
    Tensor t = *view;
    if (e.dtype == DType::kF16 || transpose[i]) {
      std::byte* dst = block.owned_.data() + offset[i];
      const std::byte* src = file.data(e);
      std::vector<float> converted;
      if (e.dtype == DType::kF16) {
        const auto n = static_cast<size_t>(e.shape.elements());
        float* out = reinterpret_cast<float*>(dst);
        if (transpose[i]) {  // converted first, then transposed into the block
          converted.resize(n);
          out = converted.data();
        }
        for (size_t k = 0; k < n; ++k) {
          uint16_t h;
          std::memcpy(&h, src + 2 * k, 2);
          out[k] = half_to_float(h);
        }
        t.dtype = DType::kF32;
        if (transpose[i]) src = reinterpret_cast<const std::byte*>(converted.data());
      }
      if (transpose[i]) {
        oihw_to_ohwi(src, dst, e.shape, dtype_size(t.dtype));
        t.shape = ohwi_shape(e.shape);
        if (t.quant.channel_scales != nullptr) t.quant.axis = ohwi_axis(t.quant.axis);
      }
      t.data = dst;
    }
    block.tensors_.push_back(t);
  }
  block.file_ = std::move(file);
  return block;
}

Result<Tensor> WeightBlock::tensor(std::string_view name) const {
  const TensorEntry* e = file_.find(name);
  if (e == nullptr) return Error{file_.path() + ": no tensor '" + std::string(name) + "'"};
  return tensors_[static_cast<size_t>(e - file_.entries().data())];
}

}  // namespace dfgap::engine
