#include "model/engine/model_file.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "common/crc32.h"
#include "model/engine/python_format.h"
#include "model/engine/strict_json.h"
#include "model/engine/test_scripts.h"

namespace dfgap::engine {
namespace {

namespace fs = std::filesystem;

using test_scripts::python_table;
using test_scripts::run_python;
using test_scripts::source_dir;
using test_scripts::split_tabs;
using test_scripts::temp_path;

struct Case {
  std::string name;
  int check = 0;
  std::string mode;
  std::string expected;
};

// The damaged files and the Python reader's verdicts (model_file_cases.py), written once.
class ModelFileCases : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(temp_path("model_cases"));
    ASSERT_EQ(run_python("model/engine/model_file_cases.py", {dir_->string()}), 0);
    std::ifstream in(*dir_ / "cases.tsv");
    cases_ = new std::vector<Case>;
    for (std::string line; std::getline(in, line);) {
      auto f = split_tabs(line);
      ASSERT_EQ(f.size(), 4u) << line;
      cases_->push_back({f[0], std::stoi(f[1]), f[2], f[3]});
    }
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete cases_;
  }
  static std::string path_of(const Case& c) { return (*dir_ / (c.name + ".dfgm")).string(); }
  static std::string verdict(const Result<ModelFile>& m, const std::string& path) {
    if (m) return "ok " + std::to_string(m->entries().size());
    EXPECT_EQ(m.error().message.rfind(path + ": ", 0), 0u) << m.error().message;
    return m.error().message.substr(path.size() + 2);
  }

  static fs::path* dir_;
  static std::vector<Case>* cases_;
};
fs::path* ModelFileCases::dir_ = nullptr;
std::vector<Case>* ModelFileCases::cases_ = nullptr;

TEST_F(ModelFileCases, EveryCheckOfTheFormatHasADamagedFile) {
  std::set<int> covered;
  for (const Case& c : *cases_) covered.insert(c.check);
  for (int check = 1; check <= 41; ++check) EXPECT_TRUE(covered.count(check)) << "check " << check;
  EXPECT_GE(cases_->size(), 100u);
}

TEST_F(ModelFileCases, TheCppReaderRefusesWhatPythonRefusesInTheSameWords) {
  for (const Case& c : *cases_) {
    SCOPED_TRACE(c.name);
    const std::string path = path_of(c);
    const std::string got = verdict(ModelFile::open(path), path);
    if (c.mode == "exact" || c.mode == "engine") {
      EXPECT_EQ(got, c.expected);
    } else {
      ASSERT_EQ(c.mode, "prefix");
      const std::string prefix = "the JSON section is not valid JSON: ";
      EXPECT_EQ(c.expected.rfind(prefix, 0), 0u);
      EXPECT_EQ(got.rfind(prefix, 0), 0u) << got;
      EXPECT_GT(got.size(), prefix.size());
    }
  }
}

TEST_F(ModelFileCases, BytesInMemoryGetTheSameVerdictAsTheFile) {
  for (const Case& c : *cases_) {
    SCOPED_TRACE(c.name);
    const std::string path = path_of(c);
    std::ifstream in(path, std::ios::binary);
    const std::string raw((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto bytes = std::as_bytes(std::span(raw.data(), raw.size()));
    EXPECT_EQ(verdict(ModelFile::open_bytes(bytes, path), path), verdict(ModelFile::open(path), path));
  }
}

TEST(ModelFile, UnreadablePathsSayWhy) {
  auto missing = ModelFile::open("/nonexistent/m.dfgm");
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().message, "/nonexistent/m.dfgm: cannot read: No such file or directory");
  auto dir = ModelFile::open("/tmp");
  ASSERT_FALSE(dir);
  EXPECT_EQ(dir.error().message, "/tmp: cannot read: Is a directory");
}

TEST(ModelFile, Crc32IsZlibs) {
  const std::string s = "123456789";
  EXPECT_EQ(crc32_of(std::as_bytes(std::span(s.data(), s.size()))), 0xCBF43926u);
}

// docs/model-format.md's worked example, byte for byte as the document shows it.
TEST(ModelFile, TheWorkedExampleReadsAsDocumented) {
  const fs::path dir = temp_path("tiny");
  ASSERT_EQ(run_python("tests/fuzz/make_seeds.py", {dir.string()}), 0);
  auto m = ModelFile::open((dir / "tiny.dfgm").string());
  ASSERT_TRUE(m) << m.error().message;
  EXPECT_EQ(m->file_size(), 512u);
  EXPECT_EQ(m->header().flags, 5u);
  EXPECT_EQ(m->header().json_size, 314u);
  EXPECT_EQ(m->header().data_offset, 384u);
  EXPECT_EQ(m->header().checksum, 0x46f576fcu);
  EXPECT_EQ(m->header().header_checksum, 0x52f21600u);
  EXPECT_EQ(m->stages(), std::vector<std::string>{"seg"});
  EXPECT_EQ(m->config()["seg"]["image_size"], 8);
  EXPECT_EQ(m->meta()["name"], "tiny");
  ASSERT_EQ(m->entries().size(), 2u);
  EXPECT_EQ(m->entries()[0].name, "seg.q");
  EXPECT_EQ(m->find("seg.nope"), nullptr);
  EXPECT_EQ(m->find("seg.a"), nullptr);
  EXPECT_EQ(m->find("seg.z"), nullptr);

  const TensorEntry* q = m->find("seg.q");
  ASSERT_NE(q, nullptr);
  EXPECT_EQ(q->dtype, DType::kI8);
  EXPECT_EQ(q->shape, (Shape{2, 2}));
  EXPECT_EQ(q->quant_axis, 0);
  EXPECT_EQ(q->scales, (std::vector<float>{0.5f, 0.25f}));
  EXPECT_EQ(q->zero_points, (std::vector<int32_t>{0, -1}));
  const auto* qb = reinterpret_cast<const int8_t*>(m->data(*q));
  EXPECT_EQ(std::vector<int8_t>(qb, qb + 4), (std::vector<int8_t>{1, -1, 127, -128}));
  // Asymmetric per-channel quantization is valid in the file but not for the engine's kernels.
  auto qv = m->tensor("seg.q");
  ASSERT_FALSE(qv);
  EXPECT_NE(qv.error().message.find("per-channel zero point 1 is -1"), std::string::npos) << qv.error().message;

  auto w = m->tensor("seg.w");
  ASSERT_TRUE(w) << w.error().message;
  EXPECT_EQ(w->dtype, DType::kF32);
  EXPECT_EQ(w->shape, (Shape{2}));
  EXPECT_EQ(reinterpret_cast<uintptr_t>(w->data) % 64, 0u);
  EXPECT_EQ(w->as<const float>()[0], 1.0f);
  EXPECT_EQ(w->as<const float>()[1], -2.0f);
  auto none = m->tensor("seg.nope");
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error().message, (dir / "tiny.dfgm").string() + ": no tensor 'seg.nope'");

  auto both = ModelFile::open((dir / "both.dfgm").string());
  ASSERT_TRUE(both) << both.error().message;
  auto u = both->tensor("pose.u");  // per tensor: scale and zero point in the view
  ASSERT_TRUE(u);
  EXPECT_EQ(u->quant.scale, 0.1f);
  EXPECT_EQ(u->quant.zero_point, 3);
  EXPECT_EQ(u->quant.channel_scales, nullptr);
  auto scalar = both->tensor("seg.scalar");
  ASSERT_TRUE(scalar);
  EXPECT_EQ(scalar->shape.rank, 0);
  EXPECT_EQ(scalar->as<const float>()[0], 3.5f);
  auto empty = both->tensor("seg.empty");
  ASSERT_TRUE(empty);
  EXPECT_EQ(empty->bytes(), 0u);
  fs::remove_all(dir);
}

// The shipped model, against the Python reader's table of it.
TEST(ModelFile, TheShippedModelOpensWithEveryTensorAsPythonReadsIt) {
  const std::string path = source_dir() + "/model/weights/dfgap-edge.dfgap";
  auto m = ModelFile::open(path);
  ASSERT_TRUE(m) << m.error().message;
  EXPECT_EQ(m->stages(), (std::vector<std::string>{"seg", "pose"}));
  EXPECT_EQ(m->entries().size(), m->header().tensor_count);
  size_t rows = 0;
  for (const auto& f : python_table(path)) {  // name dtype shape offset size sum
    ++rows;
    ASSERT_EQ(f.size(), 6u);
    const TensorEntry* e = m->find(f[0]);
    ASSERT_NE(e, nullptr) << f[0];
    EXPECT_EQ(e->dtype_name, f[1]) << f[0];
    std::string shape;
    for (int k = 0; k < e->shape.rank; ++k) {
      if (k > 0) shape += 'x';
      shape += std::to_string(e->shape[k]);
    }
    EXPECT_EQ(shape, f[2]) << f[0];
    EXPECT_EQ(std::to_string(e->offset), f[3]) << f[0];
    EXPECT_EQ(std::to_string(e->size), f[4]) << f[0];
    auto t = m->view(*e);
    ASSERT_TRUE(t) << t.error().message;
    EXPECT_EQ(reinterpret_cast<uintptr_t>(t->data) % 64, 0u);
  }
  EXPECT_EQ(rows, m->entries().size());
  EXPECT_GT(rows, 100u);
}

TEST(PythonFormat, FloatsPrintAsPythonsRepr) {
  const std::map<double, std::string> want = {
      {0.5, "0.5"},       {1.0, "1.0"},           {1e-05, "1e-05"},   {0.0001, "0.0001"},
      {1e16, "1e+16"},    {1e15, "1000000000000000.0"}, {-0.0, "-0.0"}, {1.5e300, "1.5e+300"},
      {0.1, "0.1"},       {123456789012345678.0, "1.2345678901234568e+17"}, {-1.25e-17, "-1.25e-17"},
      {3.0e-5, "3e-05"}, {12.5, "12.5"}};
  for (const auto& [v, s] : want) EXPECT_EQ(python::repr(v), s) << s;
}

TEST(PythonFormat, DumpsAndProducts) {
  const auto j = nlohmann::ordered_json::parse(R"({"b": [1, -2, 2.5, true, null], "a": "\u00e9\ud83d\ude00\n"})");
  EXPECT_EQ(python::dumps(j), R"({"b": [1, -2, 2.5, true, null], "a": "\u00e9\ud83d\ude00\n"})");
  const uint64_t dims[] = {1ull << 40, 1ull << 40, 1ull << 40};
  EXPECT_EQ(python::product(4, dims), "5316911983139663491615228241121378304");
  EXPECT_EQ(python::product(1, {}), "1");
  EXPECT_EQ(python::decimal(static_cast<python::u128>(~0ull) + 1), "18446744073709551616");
}

TEST(StrictJson, RepeatedKeysNestingAndConstants) {
  // The inner object closes (and is refused) before the outer one's syntax error is reached.
  auto inner = parse_strict_json(R"({"a": {"k": 1, "k": 2}, "b" 3})");
  ASSERT_FALSE(inner);
  EXPECT_EQ(inner.error().message, "key 'k' appears twice in one object");
  auto syntax_first = parse_strict_json(R"({"k": 1, "k" 2})");
  ASSERT_FALSE(syntax_first);
  EXPECT_NE(syntax_first.error().message.find("syntax error"), std::string::npos) << syntax_first.error().message;
  const std::string deep = std::string(kMaxJsonDepth + 1, '[') + std::string(kMaxJsonDepth + 1, ']');
  auto too_deep = parse_strict_json(deep);
  ASSERT_FALSE(too_deep);
  EXPECT_EQ(too_deep.error().message, "nested deeper than 512 levels");
  EXPECT_TRUE(parse_strict_json(std::string(kMaxJsonDepth, '[') + std::string(kMaxJsonDepth, ']')));
  // Python names NaN and Infinity only where a value starts.
  EXPECT_EQ(parse_strict_json("[1, NaN]").error().message, "'NaN' is not JSON");
  EXPECT_EQ(parse_strict_json("[-Infinity]").error().message, "'-Infinity' is not JSON");
  EXPECT_EQ(parse_strict_json(R"({"a": 1, "b": Infinity})").error().message, "'Infinity' is not JSON");
  for (const char* other : {R"({"a" NaN})", "[-NaN]", "[1 NaN]", "[Nan]"}) {
    auto r = parse_strict_json(other);
    ASSERT_FALSE(r) << other;
    EXPECT_EQ(r.error().message.find("is not JSON"), std::string::npos) << other << ": " << r.error().message;
  }
  auto ok = parse_strict_json(R"({"z": 1, "a": [{"k": 1}, {"k": 2}]})");
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->begin().key(), "z");  // document order kept
  EXPECT_EQ((*ok)["a"][1]["k"], 2);
}

}  // namespace
}  // namespace dfgap::engine
