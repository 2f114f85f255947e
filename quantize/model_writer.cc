#include "quantize/model_writer.h"

#include <algorithm>
#include <cstring>
#include <span>

#include "common/atomic_file.h"
#include "common/crc32.h"
#include "common/little_endian.h"
#include "model/engine/model_file.h"

namespace dfgap::quantize {

namespace {

constexpr uint64_t kHeaderSize = 64;
constexpr uint64_t align64(uint64_t n) { return (n + 63) / 64 * 64; }

const char* dtype_name(engine::DType t) {
  switch (t) {
    case engine::DType::kF32: return "f32";
    case engine::DType::kF16: return "f16";
    case engine::DType::kI8: return "i8";
    case engine::DType::kU8: return "u8";
    case engine::DType::kI32: return "i32";
  }
  return "?";
}

nlohmann::json table_entry(const TensorToWrite& t, uint64_t offset) {
  nlohmann::json shape = nlohmann::json::array();
  for (int i = 0; i < t.shape.rank; ++i) shape.push_back(t.shape[i]);
  nlohmann::json e = {{"name", t.name}, {"dtype", dtype_name(t.dtype)}, {"shape", std::move(shape)},
                      {"offset", offset}, {"size", t.bytes.size()}};
  if (t.quantized) {
    nlohmann::json scales = nlohmann::json::array(), zps = nlohmann::json::array();
    // float -> double is exact; nlohmann prints the shortest decimal that reads back as that
    // double, as Python's float repr does.
    for (float s : t.scales) scales.push_back(static_cast<double>(s));
    for (int32_t z : t.zero_points) zps.push_back(z);
    e["quant"] = {{"axis", t.axis}, {"scale", std::move(scales)}, {"zero_point", std::move(zps)}};
  }
  return e;
}

uint32_t stage_flags(const nlohmann::json& meta) {
  uint32_t flags = 0;
  const auto it = meta.find("stages");
  if (it == meta.end() || !it->is_array()) return 0;
  for (const auto& s : *it) {
    if (s == "seg") flags |= engine::kFlagSeg;
    if (s == "pose") flags |= engine::kFlagPose;
  }
  return flags;
}

}  // namespace

Result<std::string> serialize_model(const nlohmann::json& config, const nlohmann::json& meta,
                                    std::vector<TensorToWrite> tensors) {
  std::sort(tensors.begin(), tensors.end(),
            [](const TensorToWrite& a, const TensorToWrite& b) { return a.name < b.name; });
  nlohmann::json table = nlohmann::json::array();
  uint64_t offset = 0;
  bool quantized = false;
  for (const TensorToWrite& t : tensors) {
    const uint64_t need = static_cast<uint64_t>(t.shape.elements()) * engine::dtype_size(t.dtype);
    if (t.bytes.size() != need)
      return Error{"tensor '" + t.name + "': " + std::to_string(t.bytes.size()) + " bytes given, its shape and dtype need " +
                   std::to_string(need)};
    table.push_back(table_entry(t, offset));
    quantized = quantized || t.quantized;
    offset = align64(offset + t.bytes.size());
  }
  const uint64_t data_size = offset;
  std::string json;
  try {
    json = nlohmann::json{{"config", config}, {"meta", meta}, {"tensors", std::move(table)}}.dump();
  } catch (const nlohmann::json::exception& e) {
    return Error{std::string("config or meta cannot be written as JSON: ") + e.what()};
  }
  const uint64_t data_offset = align64(kHeaderSize + json.size());

  std::string file(data_offset + data_size, '\0');
  auto* p = reinterpret_cast<uint8_t*>(file.data());
  std::memcpy(p + kHeaderSize, json.data(), json.size());
  uint64_t cursor = 0;
  for (const TensorToWrite& t : tensors) {
    if (!t.bytes.empty()) std::memcpy(p + data_offset + cursor, t.bytes.data(), t.bytes.size());
    cursor = align64(cursor + t.bytes.size());
  }

  std::memcpy(p, "DFGAPMDL", 8);
  store_le32(p + 8, 1);
  store_le32(p + 12, static_cast<uint32_t>(kHeaderSize));
  store_le32(p + 16, stage_flags(meta) | (quantized ? engine::kFlagQuantized : 0u));
  store_le32(p + 20, static_cast<uint32_t>(tensors.size()));
  store_le64(p + 24, kHeaderSize);
  store_le64(p + 32, json.size());
  store_le64(p + 40, data_offset);
  store_le64(p + 48, data_size);
  store_le32(p + 56, crc32_of(std::span<const uint8_t>(p + kHeaderSize, file.size() - kHeaderSize)));
  store_le32(p + 60, crc32_of(std::span<const uint8_t>(p, 60)));

  Result<engine::ModelFile> back = engine::ModelFile::open_bytes(std::as_bytes(std::span(file)), "the model being written");
  if (!back) return back.error();
  return file;
}

Status write_model(const std::filesystem::path& path, const nlohmann::json& config,
                   const nlohmann::json& meta, std::vector<TensorToWrite> tensors) {
  Result<std::string> bytes = serialize_model(config, meta, std::move(tensors));
  if (!bytes) return with_context(path.string(), bytes.error());
  return write_file_atomically(path, *bytes);
}

}  // namespace dfgap::quantize
