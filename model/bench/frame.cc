#include "model/bench/frame.h"

#include <fstream>
#include <iterator>

#include <nlohmann/json.hpp>

namespace dfgap::bench {
namespace {

Result<FrameTensor> read_tensor(const std::string& dir, const nlohmann::json& doc, const char* key) {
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
  if (t.shape.size() != 4 || t.shape[0] != 1) return Error{where + ": shape must be [1, C, H, W]"};
  const std::string path = dir + "/" + doc[key]["file"].get<std::string>();
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{path + ": cannot open"};
  t.values.resize(static_cast<size_t>(n));
  in.read(reinterpret_cast<char*>(t.values.data()), static_cast<std::streamsize>(n * sizeof(float)));
  if (in.gcount() != static_cast<std::streamsize>(n * sizeof(float)) || in.peek() != std::char_traits<char>::eof())
    return Error{path + ": not " + std::to_string(n) + " float32 values"};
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
  Result<FrameTensor> image = read_tensor(dir, doc, "image");
  if (!image) return image.error();
  Result<FrameTensor> crop = read_tensor(dir, doc, "crop");
  if (!crop) return crop.error();
  f.image = std::move(*image);
  f.crop = std::move(*crop);
  return f;
}

bool copy_nchw_to_nhwc(const FrameTensor& from, const engine::Tensor& to) {
  if (to.shape.rank != 4 || to.shape[0] != 1 || from.shape[1] != to.shape[3] || from.shape[2] != to.shape[1] ||
      from.shape[3] != to.shape[2])
    return false;
  const int64_t c = from.shape[1], hw = from.shape[2] * from.shape[3];
  float* dst = to.as<float>();
  for (int64_t ch = 0; ch < c; ++ch)
    for (int64_t i = 0; i < hw; ++i) dst[i * c + ch] = from.values[static_cast<size_t>(ch * hw + i)];
  return true;
}

}  // namespace dfgap::bench
