// The pose stage against PyTorch: PoseNet of the shipped model on the golden part crops of view 0
// of tests/fixtures/tiny/test-seen (written by dfgap.golden), on the reference kernels and with
// the ViT's patch embedding and every linear on XNNPACK; and the crop step against crop.py.
#include "model/engine/graph/pose.h"

#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "dataset/view.h"
#include "model/engine/detect/paste_mask.h"
#include "model/engine/graph/golden.h"
#include "model/engine/graph/live_parts.h"
#include "model/engine/graph/part_masks.h"
#include "model/engine/graph/part_crops.h"
#include "model/engine/graph/pose_test_network.h"
#include "model/engine/test_scripts.h"

namespace dfgap::engine::graph {
namespace {

constexpr double kMaxRelative = 1e-3;  // max |a - b| / max |b| per tensor (the task's bound)
constexpr double kMaxRotationDeg = 0.1;
constexpr int kMaxParts = 16;  // the PLC's record cap (hal/plc/register_map.h), the product's bound

const std::string kSplit = "/tests/fixtures/tiny/test-seen";

testing::Parity parity(const std::vector<float>& got, const Tensor& want) {
  testing::Parity p;
  const float* w = want.as<const float>();
  for (size_t i = 0; i < got.size(); ++i) {
    if (!std::isfinite(got[i])) p.max_abs_diff = INFINITY;
    p.max_abs_diff = std::max(p.max_abs_diff, std::abs(double{got[i]} - w[i]));
    p.max_abs_want = std::max(p.max_abs_want, std::abs(double{w[i]}));
  }
  return p;
}

// The angle of R_a^T R_b, degrees.
double rotation_angle_deg(const float* a, const float* b) {
  double trace = 0;
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) trace += double{a[3 * k + i]} * b[3 * k + i];
  return std::acos(std::clamp((trace - 1) / 2, -1.0, 1.0)) * 180.0 / M_PI;
}

template <bool kXnnpack>
class Pose : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    Result<ModelFile> g = ModelFile::open(testing::golden_path());
    ASSERT_TRUE(g.ok()) << g.error().message << " (ctest's GraphGolden writes it)";
    golden_ = std::make_unique<ModelFile>(std::move(*g));
    if (kXnnpack) {
      Result<ops::xnn::ThreadPool> pool = ops::xnn::ThreadPool::create(2);
      ASSERT_TRUE(pool.ok()) << pool.error().message;
      pool_ = std::make_unique<ops::xnn::ThreadPool>(std::move(*pool));
    }
    Result<testing::PoseNetwork> n = testing::build_pose(kMaxParts, pool_.get());
    ASSERT_TRUE(n.ok()) << n.error().message;
    net_ = std::make_unique<testing::PoseNetwork>(std::move(*n));
    const Graph& graph = net_->graph;
    std::printf("%zu steps; %s\n", graph.steps(), graph.report().substr(0, graph.report().find('\n')).c_str());
    Result<int> parts = testing::load_pose_inputs(*golden_, *net_);
    ASSERT_TRUE(parts.ok()) << parts.error().message;
    parts_ = *parts;
    ASSERT_GE(parts_, 1) << "the golden view poses no part";
    Status run = graph.run();
    ASSERT_TRUE(run.ok()) << run.error().message;
  }
  static void TearDownTestSuite() {
    net_.reset();
    pool_.reset();
    golden_.reset();
  }
  void SetUp() override {
    if (!net_ || !golden_) GTEST_FAIL() << "the graph was not built or run";
  }

  static Tensor want(const std::string& what) {
    Result<Tensor> t = golden_->tensor("pose.view0." + what);
    EXPECT_TRUE(t.ok()) << t.error().message;
    return t.ok() ? *t : Tensor{};
  }
  static void expect_parity(const std::string& what, const testing::Parity& p) {
    std::printf("pose.%-22s max|a-b| %.3g  max|b| %.3g  relative %.3g\n", what.c_str(), p.max_abs_diff,
                p.max_abs_want, p.relative());
    EXPECT_LE(p.relative(), kMaxRelative) << what;
  }
  // The live rows of a [P_max, ...] output against the golden (P, ...) tensor of the same layout.
  void expect_rows(const std::string& what, TensorId id) {
    const Tensor got = leading(net_->graph.tensor(id), parts_);
    const Tensor w = want(what);
    ASSERT_EQ(w.shape.elements(), got.shape.elements()) << what;
    expect_parity(what, parity({got.as<const float>(), got.as<const float>() + got.shape.elements()}, w));
  }

  static inline std::unique_ptr<ModelFile> golden_;
  static inline std::unique_ptr<ops::xnn::ThreadPool> pool_;
  static inline std::unique_ptr<testing::PoseNetwork> net_;
  static inline int parts_ = 0;

 public:
  void vit();
  void keypoints();
  void pose();
};

template <bool kXnnpack>
void Pose<kXnnpack>::vit() {
  const Tensor& t = net_->graph.tensor(net_->outputs.vit.tokens);
  const int64_t tokens = t.shape[1], d = t.shape[2];
  std::vector<float> cls, patches;  // golden layouts: (P, D) and (P, D, g, g)
  for (int p = 0; p < parts_; ++p) {
    const float* base = t.as<const float>() + p * tokens * d;
    cls.insert(cls.end(), base, base + d);
    for (int64_t c = 0; c < d; ++c)
      for (int64_t i = 1; i < tokens; ++i) patches.push_back(base[i * d + c]);
  }
  const Tensor wc = want("vit.cls"), wp = want("vit.patches");
  ASSERT_EQ(wc.shape.elements(), static_cast<int64_t>(cls.size()));
  ASSERT_EQ(wp.shape.elements(), static_cast<int64_t>(patches.size()));
  expect_parity("vit.cls", parity(cls, wc));
  expect_parity("vit.patches", parity(patches, wp));
}

template <bool kXnnpack>
void Pose<kXnnpack>::keypoints() {
  expect_rows("keypoints", net_->outputs.keypoints);
  expect_rows("keypoint_depth", net_->outputs.depths);
  expect_rows("points_3d", net_->outputs.points);
  expect_rows("encoding", net_->outputs.encoding);
}

template <bool kXnnpack>
void Pose<kXnnpack>::pose() {
  expect_rows("R", net_->outputs.rotation);
  expect_rows("t", net_->outputs.translation);
  expect_rows("log_var_rot", net_->outputs.log_var_rot);
  expect_rows("log_var_t", net_->outputs.log_var_t);
  const float* r = net_->graph.tensor(net_->outputs.rotation).as<const float>();
  const Tensor w = want("R");
  double worst = 0;
  for (int p = 0; p < parts_; ++p) worst = std::max(worst, rotation_angle_deg(r + 9 * p, w.as<const float>() + 9 * p));
  std::printf("pose.R angle to torch: at most %.3g degrees over %d parts\n", worst, parts_);
  EXPECT_LE(worst, kMaxRotationDeg);
}

using GraphPose = Pose<false>;
using GraphPoseXnnpack = Pose<true>;

TEST_F(GraphPose, VitMatchesTorch) { vit(); }
TEST_F(GraphPose, KeypointsMatchTorch) { keypoints(); }
TEST_F(GraphPose, PoseMatchesTorch) { pose(); }
TEST_F(GraphPoseXnnpack, VitMatchesTorch) { vit(); }
TEST_F(GraphPoseXnnpack, KeypointsMatchTorch) { keypoints(); }
TEST_F(GraphPoseXnnpack, PoseMatchesTorch) { pose(); }

// Only the live parts are computed: with every one of the P_max crops filled (the golden parts
// repeated), a run of 1 part gives part 0 bit for bit as a run of all of them (the reference
// kernels treat rows alike) and takes far less of this thread's CPU time (the reference kernels
// run on the caller's thread; CPU time, not wall time, so another process's load cannot change
// the verdict). Inputs are written before every run: the arena reuses their memory once the
// steps that read them are done.
double thread_cpu_ms() {
  timespec ts{};
  ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) * 1e3 + double(ts.tv_nsec) * 1e-6;
}

TEST_F(GraphPose, RunsOnlyTheLiveParts) {
  const Graph& g = net_->graph;
  auto run = [&](int parts) {
    EXPECT_TRUE(testing::load_pose_inputs(*golden_, *net_).ok());
    const Tensor& crops = g.tensor(net_->inputs.crops);
    const int64_t crop = crops.shape.elements() / kMaxParts;
    for (int p = parts_; p < kMaxParts; ++p) {
      std::memcpy(crops.as<float>() + p * crop, crops.as<float>() + (p % parts_) * crop, sizeof(float) * size_t(crop));
      std::memcpy(g.tensor(net_->inputs.geometry).as<float>() + 4 * p,
                  g.tensor(net_->inputs.geometry).as<float>() + 4 * (p % parts_), sizeof(float) * 4);
      g.tensor(net_->inputs.classes).as<int32_t>()[p] = g.tensor(net_->inputs.classes).as<int32_t>()[p % parts_];
    }
    *g.tensor(net_->inputs.count).as<int32_t>() = parts;
    const double start = thread_cpu_ms();
    EXPECT_TRUE(g.run().ok());
    const double took = thread_cpu_ms() - start;
    const float* r = g.tensor(net_->outputs.rotation).as<const float>();
    const float* t = g.tensor(net_->outputs.translation).as<const float>();
    std::vector<float> part0(r, r + 9);
    part0.insert(part0.end(), t, t + 3);
    return std::pair{part0, took};
  };
  const auto [all, all_ms] = run(kMaxParts);
  const auto [one, one_ms] = run(1);
  EXPECT_EQ(one, all);
  std::printf("reference kernels: %d parts %.0f ms, 1 part %.0f ms of CPU time\n", kMaxParts, all_ms, one_ms);
  EXPECT_LT(one_ms, all_ms / 2);
}

TEST_F(GraphPose, RefusesACountOrClassOutOfRange) {
  const Graph& g = net_->graph;
  int32_t& count = *g.tensor(net_->inputs.count).as<int32_t>();
  int32_t& cls = *g.tensor(net_->inputs.classes).as<int32_t>();
  count = kMaxParts + 1;
  Status s = g.run();
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("pose.inputs: part count 17 outside 0..16"), std::string::npos) << s.error().message;
  ASSERT_TRUE(testing::load_pose_inputs(*golden_, *net_).ok());
  const int32_t was = cls;
  cls = 9;
  s = g.run();
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("part 0: class 9 outside 0..8"), std::string::npos) << s.error().message;
  cls = was;
  ASSERT_TRUE(testing::load_pose_inputs(*golden_, *net_).ok());
  ASSERT_TRUE(g.run().ok());
}

TEST_F(GraphPose, ArenaIsPlannedForMaxParts) {
  const ArenaPlan& p = net_->graph.plan();
  size_t sum = 0;
  for (size_t b : p.bytes) sum += b;
  EXPECT_GE(p.arena_bytes, p.peak_bytes);
  EXPECT_LT(p.arena_bytes, sum / 2);
  EXPECT_EQ(net_->graph.tensor(net_->inputs.crops).shape[0], kMaxParts);
  std::printf("max %d parts: arena %zu bytes, peak %zu, sum of buffers %zu, %zu steps\n", kMaxParts, p.arena_bytes,
              p.peak_bytes, sum, net_->graph.steps());
}

// Setup errors are values that name what is wrong.
TEST(GraphPoseSetup, RefusesWhatItCannotRun) {
  Result<ModelFile> file = ModelFile::open(testing::weights_path());
  ASSERT_TRUE(file.ok()) << file.error().message;
  nlohmann::json pose = file->config()["pose"];
  const std::vector<std::string> convs = conv_weight_names(*file, kPoseConvModules);
  Result<WeightBlock> w = WeightBlock::load(std::move(*file), convs);
  ASSERT_TRUE(w.ok()) << w.error().message;
  auto build = [&](const nlohmann::json& cfg, int64_t crop) -> Status {
    GraphBuilder b;
    Layers l{b, *w};
    const PoseInputs in{b.input("crops", Shape{2, crop, crop, 3}), b.input("geometry", Shape{2, 4}),
                        b.input("classes", Shape{2}, DType::kI32), b.input("count", Shape{1}, DType::kI32)};
    Result<PoseOutputs> p = add_pose(l, cfg, 2, in);
    return p.ok() ? Status::Ok() : Status(p.error());
  };
  EXPECT_TRUE(build(pose, 112).ok());
  nlohmann::json mlp = pose;
  mlp["encoding"] = "mlp";
  Status s = build(mlp, 112);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("full pose net only"), std::string::npos) << s.error().message;
  s = build(pose, 98);  // the position embedding has rows for 112 px crops only
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("expected 2x112x112x3"), std::string::npos) << s.error().message;
  nlohmann::json wide = pose;
  wide["crop_size"] = 126;
  s = build(wide, 126);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("pose.vit.pos_embed: expected 1x82x192"), std::string::npos) << s.error().message;
}

// The crop step on the camera image and the part masks golden.py posed (torch's detections
// pasted at the view's size, or the ground-truth parts when the model detects none), then the
// pose stage on its crops.
TEST(GraphPartCrops, MatchCropPyAndFeedThePoseStage) {
  Result<ModelFile> golden = ModelFile::open(testing::golden_path());
  ASSERT_TRUE(golden.ok()) << golden.error().message;
  const std::string split = test_scripts::source_dir() + kSplit;
  Result<std::vector<std::string>> names = list_views(split);
  ASSERT_TRUE(names.ok() && !names->empty());
  Result<View> view = read_view(split, names->front(), {.rgb = true, .depth = false, .segmentation = true});
  ASSERT_TRUE(view.ok()) << view.error().message;
  const int h = view->rgb.rows, w = view->rgb.cols;
  const Eigen::Matrix3d& k = view->meta.camera.K;
  const CameraIntrinsics cam{w, h, k(0, 0), k(1, 1), k(0, 2), k(1, 2)};

  Result<testing::PoseNetwork> net = testing::build_pose(kMaxParts);
  ASSERT_TRUE(net.ok()) << net.error().message;
  // A graph of the crop step alone, then its outputs copied into the pose graph's inputs (the
  // application builds them as one graph; here each half is checked).
  GraphBuilder b;
  const PartCropInputs in{b.input("image", Shape{h, w, 3}, DType::kU8), b.input("masks", Shape{kMaxParts, h, w}, DType::kU8),
                          b.input("classes", Shape{kMaxParts}, DType::kI32), b.input("count", Shape{1}, DType::kI32)};
  Result<PartCrops> crops = add_part_crops(b, net->config, cam, in);
  ASSERT_TRUE(crops.ok()) << crops.error().message;
  for (TensorId id : {crops->crops, crops->geometry, crops->boxes, crops->classes, crops->source, crops->count})
    b.output(id);
  Result<Graph> g = b.build(ops::xnn::kReadPadBytes, 0);
  ASSERT_TRUE(g.ok()) << g.error().message;
  std::memcpy(g->tensor(in.image).data, view->rgb.data, size_t(h) * w * 3);
  // An empty mask first: it gets no crop, as golden.py skips it.
  uint8_t* masks = g->tensor(in.masks).as<uint8_t>();
  int32_t* classes = g->tensor(in.classes).as<int32_t>();
  std::memset(masks, 0, size_t(h) * w);
  classes[0] = 0;
  int m = 1;
  // The part masks golden.py posed (_part_masks): torch's detections pasted at the view's size
  // in detection order, the non-empty ones, when the model detected any; else the ground truth.
  const nlohmann::json& golden_view = golden->meta()["golden"]["views"][0];
  if (golden_view.value("pose_source", "") == "detections") {
    Result<Tensor> boxes = golden->tensor("seg.view0.det.boxes"), probs = golden->tensor("seg.view0.det.masks");
    Result<Tensor> labels = golden->tensor("seg.view0.det.labels");
    ASSERT_TRUE(boxes.ok() && probs.ok() && labels.ok());
    const int mm = static_cast<int>(probs->shape[1]);
    const int size = golden->config()["seg"]["image_size"].get<int>();
    for (int j = 0; j < boxes->shape[0] && m < kMaxParts; ++j) {
      uint8_t* mask = masks + int64_t{m} * h * w;
      detect::paste_mask(probs->as<const float>() + size_t(j) * mm * mm, mm,
                         detect::box_to_view(boxes->as<const detect::Box>()[j], size, h, w), h, w, kMaskThreshold, mask);
      if (std::count(mask, mask + size_t(h) * w, detect::kMaskInside) == 0) continue;
      classes[m++] = labels->as<const int32_t>()[j] - 1;
    }
  } else {
    for (const PartAnnotation& part : view->parts) {
      if (m == kMaxParts) break;
      uint8_t* mask = masks + int64_t{m} * h * w;
      for (int i = 0; i < h * w; ++i) mask[i] = view->instance.ptr<int32_t>()[i] == part.instance_id ? 255 : 0;
      classes[m++] = static_cast<int32_t>(part.cls);
    }
  }
  *g->tensor(in.count).as<int32_t>() = m;
  ASSERT_TRUE(g->run().ok());

  Result<Tensor> want_box = golden->tensor("pose.view0.crop_box");
  ASSERT_TRUE(want_box.ok());
  const int parts = static_cast<int>(want_box->shape[0]);
  ASSERT_GE(*g->tensor(crops->count).as<const int32_t>(), parts);
  EXPECT_EQ(g->tensor(crops->source).as<const int32_t>()[0], 1);
  for (int i = 0; i < 3 * parts; ++i)
    EXPECT_EQ(g->tensor(crops->boxes).as<const float>()[i], want_box->as<const float>()[i]) << "box value " << i;
  Result<Tensor> want_geo = golden->tensor("pose.view0.geometry");
  Result<Tensor> want_cls = golden->tensor("pose.view0.cls");
  ASSERT_TRUE(want_geo.ok() && want_cls.ok());
  for (int i = 0; i < 4 * parts; ++i)
    EXPECT_NEAR(g->tensor(crops->geometry).as<const float>()[i], want_geo->as<const float>()[i], 1e-6) << i;
  for (int i = 0; i < parts; ++i) EXPECT_EQ(g->tensor(crops->classes).as<const int32_t>()[i], want_cls->as<const int32_t>()[i]);
  std::vector<float> want_crop(size_t(parts) * 112 * 112 * 3);
  const Tensor want_view{DType::kF32, Shape{parts, 112, 112, 3}, want_crop.data(), {}};
  ASSERT_TRUE(testing::load_parts_nhwc(*golden, "pose.view0.crop", want_view).ok());
  double worst = 0;
  for (size_t i = 0; i < want_crop.size(); ++i)
    worst = std::max(worst, std::abs(double{g->tensor(crops->crops).as<const float>()[i]} - want_crop[i]));
  std::printf("pose.crop: %d parts, max |a - b| %.3g\n", parts, worst);
  EXPECT_LE(worst, 1e-5);

  // Those crops through the pose stage give torch's rotations.
  const Graph& pg = net->graph;
  const auto copy = [&](TensorId from, TensorId to) {
    std::memcpy(pg.tensor(to).data, g->tensor(from).data, g->tensor(from).bytes());
  };
  copy(crops->crops, net->inputs.crops);
  copy(crops->geometry, net->inputs.geometry);
  copy(crops->classes, net->inputs.classes);
  *pg.tensor(net->inputs.count).as<int32_t>() = parts;
  ASSERT_TRUE(pg.run().ok());
  Result<Tensor> want_r = golden->tensor("pose.view0.R");
  ASSERT_TRUE(want_r.ok());
  for (int p = 0; p < parts; ++p)
    EXPECT_LE(rotation_angle_deg(pg.tensor(net->outputs.rotation).as<const float>() + 9 * p,
                                 want_r->as<const float>() + 9 * p),
              kMaxRotationDeg);
}

}  // namespace
}  // namespace dfgap::engine::graph
