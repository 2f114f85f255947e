#include "quantize/model_writer.h"

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <gtest/gtest.h>

#include "common/crc32.h"
#include "common/little_endian.h"
#include "model/engine/model_file.h"
#include "model/engine/test_scripts.h"

namespace dfgap::quantize {
namespace {

namespace ts = engine::test_scripts;

std::string read_all(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

template <class T>
TensorToWrite tensor(std::string name, engine::DType dtype, engine::Shape shape, std::vector<T> values) {
  TensorToWrite t{std::move(name), dtype, shape, {}, false, -1, {}, {}};
  t.bytes.resize(values.size() * sizeof(T));
  std::memcpy(t.bytes.data(), values.data(), t.bytes.size());
  return t;
}

TensorToWrite quantized(TensorToWrite t, int axis, std::vector<float> scales, std::vector<int32_t> zps) {
  t.quantized = true;
  t.axis = axis;
  t.scales = std::move(scales);
  t.zero_points = std::move(zps);
  return t;
}

// The content write_model_case.py writes with the Python writer.
std::vector<TensorToWrite> case_tensors() {
  using engine::DType;
  std::vector<TensorToWrite> t;
  t.push_back(quantized(tensor<int8_t>("seg.conv.weight", DType::kI8, {3, 2}, {1, -127, 127, 0, -5, 3}), 0,
                        {0.1f, 1e-5f, 3.0f}, {0, 0, 0}));
  t.push_back(quantized(tensor<int32_t>("seg.conv.bias", DType::kI32, {3}, {100, -7, 0}), 0,
                        {0.001f, 1e-7f, 0.03f}, {0, 0, 0}));
  t.push_back(tensor<float>("seg.norm.weight", DType::kF32, {3}, {0.5f, 1.25e-7f, -3.0f}));
  t.push_back(tensor<uint16_t>("pose.head.weight", DType::kF16, {2}, {0x3c00, 0x4000}));
  t.push_back(quantized(tensor<uint8_t>("pose.mask", DType::kU8, {3}, {0, 255, 3}), -1, {0.0078125f}, {128}));
  return t;
}

const nlohmann::json kCaseConfig = nlohmann::json::parse(
    R"({"seg": {"image_size": 256, "eps": 1e-5, "name": "ünï"}, "pose": {"lr": 0.0005}})");
const nlohmann::json kCaseMeta = nlohmann::json::parse(
    R"({"name": "case", "producer": "dfgap-quantize", "producer_version": "1.0", "stages": ["seg", "pose"]})");

TEST(ModelWriter, SameBytesAsThePythonWriter) {
  const std::filesystem::path py = ts::temp_path("writer_py.dfgm");
  ASSERT_EQ(ts::run_python("quantize/write_model_case.py", {py.string()}), 0);
  Result<std::string> ours = serialize_model(kCaseConfig, kCaseMeta, case_tensors());
  ASSERT_TRUE(ours) << ours.error().message;
  const std::string theirs = read_all(py);
  std::filesystem::remove(py);
  EXPECT_EQ(ours->size(), theirs.size());
  EXPECT_TRUE(*ours == theirs) << "the C++ and Python writers differ";
}

TEST(ModelWriter, RoundTripThroughTheEngineLoader) {
  const std::filesystem::path path = ts::temp_path("writer_rt.dfgm");
  ASSERT_TRUE(write_model(path, kCaseConfig, kCaseMeta, case_tensors()).ok());
  Result<engine::ModelFile> f = engine::ModelFile::open(path.string());
  std::filesystem::remove(path);
  ASSERT_TRUE(f) << f.error().message;
  EXPECT_EQ(f->header().flags, engine::kFlagSeg | engine::kFlagPose | engine::kFlagQuantized);
  const engine::TensorEntry* w = f->find("seg.conv.weight");
  ASSERT_NE(w, nullptr);
  EXPECT_EQ(w->quant_axis, 0);
  EXPECT_EQ(w->scales, (std::vector<float>{0.1f, 1e-5f, 3.0f}));
  const auto* q = reinterpret_cast<const int8_t*>(f->data(*w));
  EXPECT_EQ(q[1], -127);
  const engine::TensorEntry* m = f->find("pose.mask");
  ASSERT_NE(m, nullptr);
  EXPECT_EQ(m->zero_points, (std::vector<int32_t>{128}));
  EXPECT_EQ(f->config()["seg"]["name"], "ünï");
}

// The shipped float model, re-serialized from what the engine reads of it, is the same file:
// config floats, f16 data, padding and checksums all as the Python exporter wrote them.
TEST(ModelWriter, ReproducesTheShippedModelFromItsContent) {
  const std::string path = ts::source_dir() + "/model/weights/dfgap-edge.dfgap";
  Result<engine::ModelFile> f = engine::ModelFile::open(path);
  ASSERT_TRUE(f) << f.error().message;
  std::vector<TensorToWrite> tensors;
  for (const engine::TensorEntry& e : f->entries()) {
    TensorToWrite t{e.name, e.dtype, e.shape, {}, e.quantized, e.quant_axis, e.scales, e.zero_points};
    t.bytes.assign(f->data(e), f->data(e) + e.size);
    tensors.push_back(std::move(t));
  }
  Result<std::string> bytes = serialize_model(f->config(), f->meta(), std::move(tensors));
  ASSERT_TRUE(bytes) << bytes.error().message;
  EXPECT_TRUE(*bytes == read_all(path));
}

TEST(ModelWriter, RefusesWhatTheFormatCannotHold) {
  std::vector<TensorToWrite> t = case_tensors();
  t[0].bytes.pop_back();
  Result<std::string> r = serialize_model(kCaseConfig, kCaseMeta, t);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message, "tensor 'seg.conv.weight': 5 bytes given, its shape and dtype need 6");

  t = case_tensors();
  t[1].scales[2] = 0.0f;  // the loader's rule 37
  r = serialize_model(kCaseConfig, kCaseMeta, t);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("tensor 'seg.conv.bias': quant.scale[2] is 0"), std::string::npos)
      << r.error().message;

  t = case_tensors();
  t[2].name = "head.weight";  // no stage prefix
  r = serialize_model(kCaseConfig, kCaseMeta, t);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("must start with a present stage"), std::string::npos) << r.error().message;
}

// A scale damaged after writing (checksums recomputed, so only the scale is wrong) is refused by
// the engine's loader, naming the tensor.
TEST(ModelWriter, LoaderRefusesACorruptedScale) {
  Result<std::string> bytes = serialize_model(kCaseConfig, kCaseMeta, case_tensors());
  ASSERT_TRUE(bytes);
  std::string file = *bytes;
  // seg.conv.weight's first scale, 0.1f written as the double it is
  const size_t at = file.find("\"scale\":[0.10000000149011612,");
  ASSERT_NE(at, std::string::npos);
  file.replace(at + 9, 19, "-.10000000149011612");  // same length, not a valid JSON number
  auto* p = reinterpret_cast<uint8_t*>(file.data());
  store_le32(p + 56, crc32_of(std::span<const uint8_t>(p + 64, file.size() - 64)));
  store_le32(p + 60, crc32_of(std::span<const uint8_t>(p, 60)));
  Result<engine::ModelFile> f = engine::ModelFile::open_bytes(std::as_bytes(std::span(file)), "damaged.dfgm");
  ASSERT_FALSE(f);
  EXPECT_NE(f.error().message.find("damaged.dfgm: the JSON section is not valid JSON"), std::string::npos)
      << f.error().message;
  file.replace(at + 9, 19, "0.00000000000000000");  // a well-formed zero scale
  store_le32(p + 56, crc32_of(std::span<const uint8_t>(p + 64, file.size() - 64)));
  store_le32(p + 60, crc32_of(std::span<const uint8_t>(p, 60)));
  f = engine::ModelFile::open_bytes(std::as_bytes(std::span(file)), "damaged.dfgm");
  ASSERT_FALSE(f);
  EXPECT_NE(f.error().message.find("tensor 'seg.conv.weight': quant.scale[0] is 0"), std::string::npos)
      << f.error().message;
}

}  // namespace
}  // namespace dfgap::quantize
