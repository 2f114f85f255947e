// The pose stage as the quantizer makes it int8: calibrated on a fixture split's ground-truth
// parts through the crop step (quantize/pose_network.h), written into an int8 model file, loaded
// by the engine and run on the golden view's crops next to the float stage, on the reference
// kernels and on XNNPACK: rotation within a few degrees, translation and keypoints close; and,
// like graph/pose_no_allocation_test.cc, repeated runs with a changing part count allocate
// nothing (this binary counts every heap call: common/malloc_counter.h).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/malloc_counter.h"
#include "model/engine/graph/golden.h"
#include "model/engine/graph/pose_test_network.h"
#include "model/engine/model_file.h"
#include "model/engine/ops/xnnpack/thread_pool.h"
#include "model/engine/test_scripts.h"
#include "quantize/calibrator.h"
#include "quantize/int8_model.h"
#include "quantize/part_frames.h"
#include "quantize/pose_network.h"

namespace dfgap::quantize {
namespace {

namespace ts = engine::test_scripts;
namespace eg = engine::graph;

constexpr int kMaxParts = 16;

// The shipped calibration frames (a split of val views with their annotations); the golden view
// is a test-seen one, so the stage is compared on crops it was not calibrated on.
std::string calibration_split() { return ts::source_dir() + "/model/weights/calibration"; }
constexpr size_t kCalibrationFrames = 8;

// dfgap-quantize's pose passes, in process: the int8 model (the segmentation left float) and
// the pose layers' decisions.
struct Quantized {
  std::string path;
  std::vector<LayerDecision> decisions;
};

Result<Quantized> quantize_pose() {
  Result<engine::ops::xnn::ThreadPool> pool = engine::ops::xnn::ThreadPool::create(2);
  if (!pool) return pool.error();
  Result<PartFrames> frames = ground_truth_part_frames(calibration_split(), kMaxParts, kCalibrationFrames);
  if (!frames) return frames.error();
  Result<PoseNetwork> net = build_pose_network(ts::shipped_model(), &*pool, frames->camera, kMaxParts);
  if (!net) return net.error();
  Calibrator cal(net->graph, net->layers, {CalibrationMethod::kMse, 99.99, 512});
  std::vector<Calibrator::Feed> feeds;
  for (const PartFrame& f : frames->frames)
    feeds.push_back([&net, &f](const eg::Graph&) { return feed_part_frame(*net, f); });
  for (const auto& feed : feeds)
    if (Status s = cal.observe_ranges(feed); !s) return s.error();
  for (const auto& feed : feeds)
    if (Status s = cal.observe_histograms(feed); !s) return s.error();
  cal.choose();
  for (size_t i = 0; i < 4; ++i)
    if (Status s = cal.measure_sqnr(feeds[i]); !s) return s.error();
  Quantized q{ts::temp_path("pose-int8.dfgap").string(), cal.decide(20.0)};
  Result<engine::ModelFile> file = engine::ModelFile::open(ts::shipped_model());
  if (!file) return file.error();
  Result<std::string> bytes = make_int8_model(*file, q.decisions, {{"method", "mse"}}, "test-pose-int8");
  if (!bytes) return bytes.error();
  std::ofstream out(q.path, std::ios::binary);
  out.write(bytes->data(), static_cast<std::streamsize>(bytes->size()));
  if (!out) return Error{q.path + ": cannot write"};
  return q;
}

double angle_deg(const float* a, const float* b) {  // the rotation taking b to a
  double trace = 0;
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) trace += double(a[k * 3 + i]) * b[k * 3 + i];
  return std::acos(std::clamp((trace - 1.0) / 2.0, -1.0, 1.0)) * 180.0 / M_PI;
}

double sqnr_db(const engine::Tensor& r, const engine::Tensor& g, int parts) {
  const int64_t n = r.shape.elements() / r.shape[0] * parts;
  double signal = 0, noise = 0;
  for (int64_t i = 0; i < n; ++i) {
    const double d = double(r.as<const float>()[i]) - g.as<const float>()[i];
    signal += double(r.as<const float>()[i]) * r.as<const float>()[i];
    noise += d * d;
  }
  return 10.0 * std::log10(signal / std::max(noise, 1e-30));
}

class PoseInt8 : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    Result<Quantized> q = quantize_pose();
    ASSERT_TRUE(q.ok()) << q.error().message;
    quantized_ = std::make_unique<Quantized>(std::move(*q));
    Result<engine::ModelFile> golden = engine::ModelFile::open(eg::testing::golden_path());
    ASSERT_TRUE(golden.ok()) << golden.error().message;
    golden_ = std::make_unique<engine::ModelFile>(std::move(*golden));
  }
  // The int8 model is written per test process: /tmp kept one 10 MB file per run.
  static void TearDownTestSuite() {
    if (quantized_) std::filesystem::remove(quantized_->path);
    quantized_.reset();
    golden_.reset();
  }
  static inline std::unique_ptr<Quantized> quantized_;
  static inline std::unique_ptr<engine::ModelFile> golden_;

  // The float and the int8 stage on the golden view's crops; the worst rotation angle between
  // them (degrees), the largest translation difference (metres) and the keypoints' SQNR.
  void compare(const engine::ops::xnn::ThreadPool* pool, const char* what, double max_deg, double max_t_m,
               double min_keypoint_db) {
    ASSERT_TRUE(quantized_);
    compare_model(quantized_->path, pool, what, max_deg, max_t_m, min_keypoint_db);
  }
  void compare_model(const std::string& model, const engine::ops::xnn::ThreadPool* pool, const char* what,
                     double max_deg, double max_t_m, double min_keypoint_db) {
    Result<eg::testing::PoseNetwork> f = eg::testing::build_pose(kMaxParts, pool);
    ASSERT_TRUE(f.ok()) << f.error().message;
    Result<eg::testing::PoseNetwork> q = eg::testing::build_pose(kMaxParts, pool, model);
    ASSERT_TRUE(q.ok()) << q.error().message;
    Result<int> parts = eg::testing::load_pose_inputs(*golden_, *f);
    ASSERT_TRUE(parts.ok()) << parts.error().message;
    ASSERT_TRUE(eg::testing::load_pose_inputs(*golden_, *q).ok());
    ASSERT_GT(*parts, 0);
    ASSERT_TRUE(f->graph.run().ok());
    ASSERT_TRUE(q->graph.run().ok());
    const float* rf = f->graph.tensor(f->outputs.rotation).as<const float>();
    const float* rq = q->graph.tensor(q->outputs.rotation).as<const float>();
    const float* tf = f->graph.tensor(f->outputs.translation).as<const float>();
    const float* tq = q->graph.tensor(q->outputs.translation).as<const float>();
    double worst_deg = 0, worst_t = 0;
    for (int p = 0; p < *parts; ++p) {
      worst_deg = std::max(worst_deg, angle_deg(rq + 9 * p, rf + 9 * p));
      for (int i = 0; i < 3; ++i) worst_t = std::max(worst_t, double(std::abs(tq[3 * p + i] - tf[3 * p + i])));
    }
    auto sqnr_of = [&](eg::TensorId fi, eg::TensorId qi) {
      return sqnr_db(f->graph.tensor(fi), q->graph.tensor(qi), *parts);
    };
    const double kp_db = sqnr_of(f->outputs.keypoints, q->outputs.keypoints);
    const double tokens_db = sqnr_of(f->outputs.vit.tokens, q->outputs.vit.tokens);
    std::printf("%s: %d parts, rotation within %.3f deg of float, translation within %.4f m, keypoints %.1f dB, "
                "ViT tokens %.1f dB\n",
                what, *parts, worst_deg, worst_t, kp_db, tokens_db);
    EXPECT_LE(worst_deg, max_deg) << what;
    EXPECT_LE(worst_t, max_t_m) << what;
    EXPECT_GE(kp_db, min_keypoint_db) << what;
  }
};

TEST_F(PoseInt8, MostPoseLayersAreInt8) {
  ASSERT_TRUE(quantized_);
  size_t int8 = 0;
  for (const LayerDecision& d : quantized_->decisions) {
    int8 += d.int8;
    EXPECT_TRUE(d.int8 || !d.reason.empty()) << d.layer.module << " stays float without a reason";
  }
  EXPECT_GE(int8 * 10, quantized_->decisions.size() * 9) << int8 << " of " << quantized_->decisions.size();
  Result<engine::ModelFile> file = engine::ModelFile::open(quantized_->path);
  ASSERT_TRUE(file.ok()) << file.error().message;
  const engine::TensorEntry* patch = file->find("pose.vit.patch_embed.weight");
  ASSERT_NE(patch, nullptr);
  EXPECT_EQ(patch->dtype, engine::DType::kI8);
}

// The golden view's two crops are two parts of the per-part spread that
// CloseToFloatOnTheFixtureViewsParts measures, so their bound is a worst case, not a median. The
// golden view is of the far-camera benchmark, outside what the shipped (gripper) model was trained
// for. Measured (8 calibration views): 5.6 deg and 1.7 cm, keypoints 40 dB, the ViT's tokens
// 22 dB, the same on XNNPACK; the shipped int8 model (16 views) 2.3 deg and 0.5 cm.
constexpr double kGoldenMaxDeg = 8.0, kGoldenMaxShiftM = 0.1;
TEST_F(PoseInt8, CloseToFloatOnTheGoldenCrops) {
  compare(nullptr, "pose int8, reference", kGoldenMaxDeg, kGoldenMaxShiftM, 35.0);
}

TEST_F(PoseInt8, CloseToFloatOnTheGoldenCropsWithXnnpack) {
  Result<engine::ops::xnn::ThreadPool> pool = engine::ops::xnn::ThreadPool::create(2);
  ASSERT_TRUE(pool.ok()) << pool.error().message;
  compare(&*pool, "pose int8, xnnpack", kGoldenMaxDeg, kGoldenMaxShiftM, 35.0);
}

// The committed int8 model (deploy/quantize.sh: 16 calibration views) loads and poses the
// golden crops close to float too (measured: 2.3 deg, 0.5 cm).
TEST_F(PoseInt8, TheShippedInt8ModelIsCloseToFloat) {
  const std::string model = ts::source_dir() + "/model/weights/dfgap-edge-int8.dfgap";
  Result<engine::ops::xnn::ThreadPool> pool = engine::ops::xnn::ThreadPool::create(2);
  ASSERT_TRUE(pool.ok()) << pool.error().message;
  compare_model(model, &*pool, "shipped int8 model, xnnpack", kGoldenMaxDeg, kGoldenMaxShiftM, 35.0);
}

// Through the crop step on the gripper fixture's ground-truth parts (views the calibration did
// not see): the rotation angle and translation shift between the int8 and the float stage per
// part. Measured over 24 parts: rotation median 1.29, worst 11.1 deg; translation median 1.8 cm,
// worst 10 cm. Translation is judged against the float model's own error on the same parts
// (ground truth, camera frame): measured 2026-12-25, float median 13.6 cm, worst 52.7 cm; int8
// median 13.2 cm, worst 52.7 cm.
TEST_F(PoseInt8, CloseToFloatOnTheFixtureViewsParts) {
  ASSERT_TRUE(quantized_);
  std::vector<double> angles, shifts, float_errors, int8_errors;  // translation errors against the truth
  for (const char* s : {"/tests/fixtures/gripper/test-seen", "/tests/fixtures/gripper/test-unseen"}) {
    Result<PartFrames> frames = ground_truth_part_frames(ts::source_dir() + s, kMaxParts, 8);
    ASSERT_TRUE(frames.ok()) << frames.error().message;
    Result<PoseNetwork> f = build_pose_network(ts::shipped_model(), nullptr, frames->camera, kMaxParts);
    ASSERT_TRUE(f.ok()) << f.error().message;
    Result<PoseNetwork> q = build_pose_network(quantized_->path, nullptr, frames->camera, kMaxParts, true);
    ASSERT_TRUE(q.ok()) << q.error().message;
    for (const PartFrame& frame : frames->frames) {
      ASSERT_TRUE(feed_part_frame(*f, frame).ok());
      ASSERT_TRUE(feed_part_frame(*q, frame).ok());
      ASSERT_TRUE(f->graph.run().ok());
      ASSERT_TRUE(q->graph.run().ok());
      const int parts = *f->graph.tensor(f->crops.count).as<const int32_t>();
      ASSERT_EQ(parts, *q->graph.tensor(q->crops.count).as<const int32_t>());
      const float* rf = f->graph.tensor(f->pose.rotation).as<const float>();
      const float* rq = q->graph.tensor(q->pose.rotation).as<const float>();
      const float* tf = f->graph.tensor(f->pose.translation).as<const float>();
      const float* tq = q->graph.tensor(q->pose.translation).as<const float>();
      for (int p = 0; p < parts; ++p) {
        angles.push_back(angle_deg(rq + 9 * p, rf + 9 * p));
        shifts.push_back(std::hypot(tq[3 * p] - tf[3 * p], tq[3 * p + 1] - tf[3 * p + 1], tq[3 * p + 2] - tf[3 * p + 2]));
        const std::array<double, 3>& g = frame.t_camera[size_t(p)];
        float_errors.push_back(std::hypot(tf[3 * p] - g[0], tf[3 * p + 1] - g[1], tf[3 * p + 2] - g[2]));
        int8_errors.push_back(std::hypot(tq[3 * p] - g[0], tq[3 * p + 1] - g[1], tq[3 * p + 2] - g[2]));
      }
    }
  }
  ASSERT_GE(angles.size(), 4u);
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  const double worst = *std::max_element(angles.begin(), angles.end());
  const double worst_t = *std::max_element(shifts.begin(), shifts.end());
  std::printf("pose int8 vs float over %zu fixture parts: rotation median %.3f, worst %.3f deg; translation median "
              "%.4f, worst %.4f m\n",
              angles.size(), median(angles), worst, median(shifts), worst_t);
  const double float_worst = *std::max_element(float_errors.begin(), float_errors.end());
  const double int8_worst = *std::max_element(int8_errors.begin(), int8_errors.end());
  std::printf("translation error against the truth: float median %.4f, worst %.4f m; int8 median %.4f, worst %.4f m\n",
              median(float_errors), float_worst, median(int8_errors), int8_worst);
  EXPECT_LE(median(angles), 1.5);
  EXPECT_LE(worst, 15.0);
  EXPECT_LE(median(shifts), 0.03);
  // Quantization costs at most 3 cm of the median error and 10 cm of the worst part's, and no
  // part moves from float by more than half of float's own worst error.
  EXPECT_LE(median(int8_errors), median(float_errors) + 0.03);
  EXPECT_LE(int8_worst, float_worst + 0.10);
  EXPECT_LE(worst_t, 0.5 * float_worst);
}

// Repeated runs of the int8 stage with the live count going parts, 1, parts, 0, parts.
void expect_no_allocation(const std::string& model, const engine::ops::xnn::ThreadPool* pool, const char* what) {
  Result<engine::ModelFile> golden = engine::ModelFile::open(eg::testing::golden_path());
  ASSERT_TRUE(golden.ok()) << golden.error().message;
  Result<eg::testing::PoseNetwork> net = eg::testing::build_pose(kMaxParts, pool, model);
  ASSERT_TRUE(net.ok()) << net.error().message;
  Result<int> parts = eg::testing::load_pose_inputs(*golden, *net);
  ASSERT_TRUE(parts.ok()) << parts.error().message;
  int32_t& count = *net->graph.tensor(net->inputs.count).as<int32_t>();
  const engine::Tensor inputs[] = {net->graph.tensor(net->inputs.crops), net->graph.tensor(net->inputs.geometry),
                                   net->graph.tensor(net->inputs.classes)};
  std::vector<std::vector<uint8_t>> frame;
  for (const engine::Tensor& t : inputs) frame.emplace_back(t.as<uint8_t>(), t.as<uint8_t>() + t.bytes());
  ASSERT_TRUE(net->graph.run().ok());  // warm-up
  bool ok = true;
  const long calls = malloc_counter::allocations_in([&] {
    for (int n : {*parts, 1, *parts, 0, *parts}) {
      for (size_t i = 0; i < frame.size(); ++i) std::memcpy(inputs[i].data, frame[i].data(), frame[i].size());
      count = n;
      ok = net->graph.run().ok() && ok;
    }
  });
  EXPECT_TRUE(ok) << what;
  EXPECT_EQ(calls, 0) << what;
}

TEST_F(PoseInt8, RepeatedRunsAllocateNothing) {
  if (!malloc_counter::kAvailable) GTEST_SKIP() << "allocation hooks are off under the sanitizers";
  ASSERT_TRUE(quantized_);
  expect_no_allocation(quantized_->path, nullptr, "pose int8, reference");
  for (size_t threads : {1u, 2u}) {
    Result<engine::ops::xnn::ThreadPool> pool = engine::ops::xnn::ThreadPool::create(threads);
    ASSERT_TRUE(pool.ok()) << pool.error().message;
    expect_no_allocation(quantized_->path, &*pool, "pose int8, xnnpack");
  }
}

}  // namespace
}  // namespace dfgap::quantize
