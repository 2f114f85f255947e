#include "model/bench/frame.h"

#include <cstring>
#include <fstream>
#include <iterator>

#include <nlohmann/json.hpp>

namespace dfgap::bench {
namespace {

Result<std::vector<char>> read_exactly(const std::string& path, size_t bytes) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{path + ": cannot open"};
  std::vector<char> out(bytes);
  in.read(out.data(), static_cast<std::streamsize>(bytes));
  if (in.gcount() != static_cast<std::streamsize>(bytes) || in.peek() != std::char_traits<char>::eof())
    return Error{path + ": not " + std::to_string(bytes) + " bytes"};
  return out;
}

// rank: 4 for [1, C, H, W], 2 for [1, N].
Result<FrameTensor> read_tensor(const std::string& dir, const nlohmann::json& doc, const char* key, size_t rank) {
  const std::string where = dir + "/frame.json: " + key;
  if (!doc.contains(key) || !doc[key].is_object() || !doc[key].contains("file") || !doc[key].contains("shape") ||
      !doc[key]["file"].is_string() || !doc[key]["shape"].is_array())
    return Error{where + " needs file and shape"};
  FrameTensor t;
  int64_t n = 1;
  for (const auto& d : doc[key]["shape"]) {
    if (!d.is_number_integer() || d.get<int64_t>() <= 0) return Error{where + ": shape must be positive integers"};
    t.shape.push_back(d.get<int64_t>());
    n *= t.shape.back();
  }
  if (t.shape.size() != rank || t.shape[0] != 1)
    return Error{where + ": shape must be [1, ...] of rank " + std::to_string(rank)};
  Result<std::vector<char>> bytes =
      read_exactly(dir + "/" + doc[key]["file"].get<std::string>(), static_cast<size_t>(n) * sizeof(float));
  if (!bytes) return bytes.error();
  t.values.resize(static_cast<size_t>(n));
  std::memcpy(t.values.data(), bytes->data(), bytes->size());
  return t;
}

}  // namespace

Result<BenchFrame> read_frame(const std::string& dir) {
  std::ifstream in(dir + "/frame.json");
  if (!in) return Error{dir + "/frame.json: cannot open"};
  const nlohmann::json doc = nlohmann::json::parse(std::istreambuf_iterator<char>(in), {}, nullptr, false);
  if (doc.is_discarded() || !doc.is_object()) return Error{dir + "/frame.json: not a JSON object"};
  BenchFrame f;
  f.source = doc.value("source", "");
  if (!doc.contains("view") || !doc["view"].is_array() || doc["view"].size() != 2 || !doc["view"][0].is_number_integer() ||
      !doc["view"][1].is_number_integer() || doc["view"][0].get<int>() <= 0 || doc["view"][1].get<int>() <= 0)
    return Error{dir + "/frame.json: view must be [height, width]"};
  f.view_height = doc["view"][0].get<int>();
  f.view_width = doc["view"][1].get<int>();
  Result<FrameTensor> image = read_tensor(dir, doc, "image", 4);
  if (!image) return image.error();
  Result<FrameTensor> crop = read_tensor(dir, doc, "crop", 4);
  if (!crop) return crop.error();
  Result<FrameTensor> geometry = read_tensor(dir, doc, "geometry", 2);
  if (!geometry) return geometry.error();
  if (geometry->shape[1] != 4) return Error{dir + "/frame.json: geometry must be [1, 4]"};
  if (!doc.contains("cls") || !doc["cls"].contains("file") || !doc["cls"]["file"].is_string())
    return Error{dir + "/frame.json: cls needs a file"};
  Result<std::vector<char>> cls = read_exactly(dir + "/" + doc["cls"]["file"].get<std::string>(), sizeof(int64_t));
  if (!cls) return cls.error();
  int64_t part_class = 0;
  std::memcpy(&part_class, cls->data(), sizeof part_class);
  if (part_class < 0 || part_class > 8) return Error{dir + ": cls must be a part class 0..8"};
  f.image = std::move(*image);
  f.crop = std::move(*crop);
  f.geometry = std::move(*geometry);
  f.part_class = static_cast<int>(part_class);
  return f;
}

bool copy_nchw_to_nhwc(const FrameTensor& from, const engine::Tensor& to) {
  if (to.shape.rank != 4 || to.shape[0] < 1 || from.shape[1] != to.shape[3] || from.shape[2] != to.shape[1] ||
      from.shape[3] != to.shape[2])
    return false;
  const int64_t c = from.shape[1], hw = from.shape[2] * from.shape[3];
  float* dst = to.as<float>();
  for (int64_t ch = 0; ch < c; ++ch)
    for (int64_t i = 0; i < hw; ++i) dst[i * c + ch] = from.values[static_cast<size_t>(ch * hw + i)];
  return true;
}

}  // namespace dfgap::bench
