#pragma once
// The C++ writer of the DFGAP model file (docs/model-format.md), for the int8 models the
// quantizer makes. It writes what model/train/dfgap/model_file.py's write_model writes for the
// same content, byte for byte (canonical JSON: sorted keys, no whitespace, non-ASCII kept, each
// scale the shortest decimal of its float32), and reads its own bytes back through the engine's
// loader before anything reaches the disk, so it cannot produce a file the engine refuses.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/result.h"
#include "model/engine/tensor.h"

namespace dfgap::quantize {

struct TensorToWrite {
  std::string name;
  engine::DType dtype = engine::DType::kF32;
  engine::Shape shape;
  std::vector<std::byte> bytes;  // row-major, little endian, shape.elements() * dtype size
  bool quantized = false;
  int axis = -1;  // -1: per tensor
  std::vector<float> scales;
  std::vector<int32_t> zero_points;
};

// The file's bytes. Tensors may come in any order (they are sorted by name).
Result<std::string> serialize_model(const nlohmann::json& config, const nlohmann::json& meta,
                                    std::vector<TensorToWrite> tensors);

// serialize_model, then written to "<path>.tmp" and renamed into place.
Status write_model(const std::filesystem::path& path, const nlohmann::json& config,
                   const nlohmann::json& meta, std::vector<TensorToWrite> tensors);

}  // namespace dfgap::quantize
