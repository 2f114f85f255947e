// The int8 model the quantizer makes, loaded by the engine and run as a graph: its outputs are
// close to the float graph's on a view, on the reference kernels and on XNNPACK; the same inputs
// give the same bytes; one calibration frame is enough to make a valid model.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "model/engine/model_file.h"
#include "model/engine/ops/xnnpack/thread_pool.h"
#include "model/engine/test_scripts.h"
#include "quantize/calibration_frames.h"
#include "quantize/calibrator.h"
#include "quantize/float_network.h"
#include "quantize/int8_model.h"

namespace dfgap::quantize {
namespace {

namespace ts = engine::test_scripts;

std::string views() { return ts::source_dir() + "/tests/fixtures/gripper/test-unseen"; }

// dfgap-quantize's passes, in process.
Result<std::string> quantize(size_t frames, double min_sqnr) {
  Result<engine::ops::xnn::ThreadPool> pool = engine::ops::xnn::ThreadPool::create(1);
  if (!pool) return pool.error();
  Result<FloatNetwork> net = build_float_network(ts::shipped_model(), &*pool);
  if (!net) return net.error();
  Result<std::vector<std::vector<float>>> images = load_calibration_frames(views(), net->image_size, frames);
  if (!images) return images.error();
  Calibrator cal(net->graph, net->image, net->layers, {CalibrationMethod::kMse, 99.99, 512});
  for (const auto& f : *images)
    if (Status s = cal.observe_ranges(f); !s) return s.error();
  for (const auto& f : *images)
    if (Status s = cal.observe_histograms(f); !s) return s.error();
  cal.choose();
  if (Status s = cal.measure_sqnr((*images)[0]); !s) return s.error();
  Result<engine::ModelFile> file = engine::ModelFile::open(ts::shipped_model());
  if (!file) return file.error();
  return make_int8_model(*file, cal.decide(min_sqnr), {{"method", "mse"}}, "test-int8");
}

// The network of `model` run on the first fixture view.
Result<FloatNetwork> run(const std::string& model, const engine::ops::xnn::ThreadPool* pool) {
  Result<FloatNetwork> net = build_float_network(model, pool, true);
  if (!net) return net.error();
  Result<std::vector<std::vector<float>>> images = load_calibration_frames(views(), net->image_size, 1);
  if (!images) return images.error();
  const engine::Tensor& in = net->graph.tensor(net->image);
  std::memcpy(in.data, (*images)[0].data(), (*images)[0].size() * sizeof(float));
  if (Status s = net->graph.run(); !s) return s.error();
  return net;
}

std::span<const float> values(const FloatNetwork& n, engine::graph::TensorId id) {
  const engine::Tensor& t = n.graph.tensor(id);
  return {t.as<const float>(), static_cast<size_t>(t.shape.elements())};
}

double box_iou(const float* a, const float* b) {
  const double w = std::max(0.0, double(std::min(a[2], b[2])) - std::max(a[0], b[0]));
  const double h = std::max(0.0, double(std::min(a[3], b[3])) - std::max(a[1], b[1]));
  const double i = w * h, u = double(a[2] - a[0]) * (a[3] - a[1]) + double(b[2] - b[0]) * (b[3] - b[1]) - i;
  return u > 0 ? i / u : 0.0;
}

// The int8 graph against the float one on a view of the model's benchmark: the pyramid and the
// mixture model within 24 dB SQNR, and the top proposals found again. Measured (4 calibration
// frames, the gripper model on the gripper fixture's first unseen view): the pyramid 27.5-32.2 dB,
// the mixture 32.0-46.9 dB, 50 of 50 proposals found again; on a view of the other benchmark (far,
// small objects the model was not trained for) p2 fell to 20.3 dB. What the unit reports moves
// less: AP50 within 0.44 of float on 1,000 test views (docs/quantization.md).
void compare_with_float(const engine::ops::xnn::ThreadPool* pool) {
  Result<std::string> bytes = quantize(4, 20.0);
  ASSERT_TRUE(bytes) << bytes.error().message;
  const std::filesystem::path path = ts::temp_path("int8.dfgap");
  {
    std::ofstream out(path, std::ios::binary);
    out.write(bytes->data(), static_cast<std::streamsize>(bytes->size()));
  }
  Result<FloatNetwork> f = run(ts::shipped_model(), pool);
  Result<FloatNetwork> q = run(path.string(), pool);
  std::filesystem::remove(path);
  ASSERT_TRUE(f) << f.error().message;
  ASSERT_TRUE(q) << q.error().message;
  EXPECT_TRUE(f->layers.size() > q->layers.size()) << "the int8 graph still records every layer as float";
  // (each graph's own tensor ids: the int8 one has more tensors)
  using Pick = engine::graph::TensorId (*)(const FloatNetwork&);
  const std::pair<const char*, Pick> tensors[] = {
      {"p2", [](const FloatNetwork& n) { return n.features.p2; }},
      {"p3", [](const FloatNetwork& n) { return n.features.p3; }},
      {"p4", [](const FloatNetwork& n) { return n.features.p4; }},
      {"p5", [](const FloatNetwork& n) { return n.features.p5; }},
      {"mpm.mu", [](const FloatNetwork& n) { return n.features.mixture.mu; }},
      {"mpm.sigma", [](const FloatNetwork& n) { return n.features.mixture.sigma; }},
      {"mpm.map", [](const FloatNetwork& n) { return n.features.mixture.map; }}};
  for (const auto& [name, pick] : tensors) {
    const double db = sqnr_db(values(*f, pick(*f)), values(*q, pick(*q)));
    std::printf("int8 vs float %-10s SQNR %.1f dB\n", name, db);
    EXPECT_GE(db, 24.0) << name;
  }
  // Of float's 50 best proposals, how many int8 finds again (IoU >= 0.7 with one of its 100 best).
  const float* fb = f->graph.tensor(f->rpn.boxes).as<const float>();
  const float* qb = q->graph.tensor(q->rpn.boxes).as<const float>();
  int found = 0;
  for (int i = 0; i < 50; ++i) {
    double best = 0;
    for (int j = 0; j < 100; ++j) best = std::max(best, box_iou(fb + 4 * i, qb + 4 * j));
    found += best >= 0.7;
  }
  std::printf("int8 finds %d of float's 50 best proposals again\n", found);
  EXPECT_GE(found, 45);
}

TEST(Int8Model, OneCalibrationFrameMakesAModelTheEngineLoads) {
  Result<std::string> bytes = quantize(1, -1000.0);
  ASSERT_TRUE(bytes) << bytes.error().message;
  Result<engine::ModelFile> f = engine::ModelFile::open_bytes(std::as_bytes(std::span(*bytes)), "int8");
  ASSERT_TRUE(f) << f.error().message;
  EXPECT_TRUE(f->header().flags & engine::kFlagQuantized);
  const engine::TensorEntry* w = f->find("seg.backbone.conv1.0.weight");
  ASSERT_NE(w, nullptr);
  EXPECT_EQ(w->dtype, engine::DType::kI8);
  EXPECT_EQ(f->find("seg.backbone.conv1.1.running_mean"), nullptr);  // the folded batch norm is gone
  EXPECT_TRUE(f->config()["int8"]["layers"].contains("seg.backbone.conv1.0"));
}

TEST(Int8Model, SameInputsSameBytes) {
  Result<std::string> a = quantize(2, 20.0), b = quantize(2, 20.0);
  ASSERT_TRUE(a && b);
  EXPECT_TRUE(*a == *b);
}

TEST(Int8Graph, CloseToFloatOnReferenceKernels) { compare_with_float(nullptr); }

TEST(Int8Graph, CloseToFloatOnXnnpack) {
  Result<engine::ops::xnn::ThreadPool> pool = engine::ops::xnn::ThreadPool::create(2);
  ASSERT_TRUE(pool) << pool.error().message;
  compare_with_float(&*pool);
}

}  // namespace
}  // namespace dfgap::quantize
