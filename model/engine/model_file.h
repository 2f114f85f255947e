#pragma once
// An opened DFGAP model file (docs/model-format.md): its bytes mapped read-only, every check of
// the format's Validation section passed once here, and views of its tensors pointing into the
// mapping. After open() returns, nothing in the file is checked again: the engine's loop trusts
// every pointer, shape and quantization parameter it gets from here.
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/result.h"
#include "model/engine/file_bytes.h"
#include "model/engine/tensor.h"

namespace dfgap::engine {

struct ModelHeader {
  uint32_t version = 0;
  uint32_t header_size = 0;
  uint32_t flags = 0;
  uint32_t tensor_count = 0;
  uint64_t json_offset = 0;
  uint64_t json_size = 0;
  uint64_t data_offset = 0;
  uint64_t data_size = 0;
  uint32_t checksum = 0;
  uint32_t header_checksum = 0;
};

inline constexpr uint32_t kFlagSeg = 1u << 0;
inline constexpr uint32_t kFlagPose = 1u << 1;
inline constexpr uint32_t kFlagQuantized = 1u << 2;

// One row of the tensor table, checked. Scales are the file's doubles converted to float
// (exact, as the format promises), owned here so a Tensor's channel_scales can point at them.
struct TensorEntry {
  std::string name;
  std::string dtype_name;  // as in the file: f32 f16 i8 u8 i32
  DType dtype = DType::kF32;
  Shape shape;
  uint64_t offset = 0;  // from the data section's start
  uint64_t size = 0;    // bytes
  bool quantized = false;
  int quant_axis = -1;  // -1: per tensor
  std::vector<float> scales;
  std::vector<int32_t> zero_points;
};

class ModelFile {
 public:
  // Every error reads "<path>: <problem>", the problem worded as docs/model-format.md has it.
  static Result<ModelFile> open(const std::string& path);
  // The same checks on bytes in memory (copied, so tensors are 64-byte aligned); `name` stands
  // for the path in messages.
  static Result<ModelFile> open_bytes(std::span<const std::byte> bytes, const std::string& name);

  const std::string& path() const { return path_; }
  const ModelHeader& header() const { return header_; }
  const nlohmann::json& config() const { return config_; }
  const nlohmann::json& meta() const { return meta_; }
  const std::vector<std::string>& stages() const { return stages_; }
  // In name order (UTF-8 bytes), as in the file.
  std::span<const TensorEntry> entries() const { return entries_; }
  // Binary search of the sorted table; null when absent.
  const TensorEntry* find(std::string_view name) const;
  // The entry's bytes in the mapping (read-only memory: never write through them).
  const std::byte* data(const TensorEntry& e) const;
  // A view of the tensor as stored. Fails for a name not in the file, and for per-channel
  // quantization with non-zero zero points, which the engine's Quantization cannot express.
  Result<Tensor> tensor(std::string_view name) const;
  Result<Tensor> view(const TensorEntry& e) const;
  size_t file_size() const { return bytes_.size(); }

 private:
  std::string path_;
  FileBytes bytes_;
  ModelHeader header_;
  nlohmann::json config_;
  nlohmann::json meta_;
  std::vector<std::string> stages_;
  std::vector<TensorEntry> entries_;

  static Result<ModelFile> validate(FileBytes bytes, const std::string& path);
};

}  // namespace dfgap::engine
