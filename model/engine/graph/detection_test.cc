// The RoI heads of the float graph against PyTorch: the shipped model end to end on the golden
// input (tests/fixtures/tiny/test-seen, view 0; dfgap.golden run with --score-threshold 0.01,
// which fills the 48-detection cap), its detections, their
// 28 x 28 mask probabilities and the masks pasted into the view for the pose stage.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "model/engine/detect/crop_geometry.h"
#include "model/engine/detect/paste_mask.h"
#include "model/engine/detect/part_crop.h"
#include "model/engine/graph/golden.h"
#include "model/engine/graph/test_network.h"

namespace dfgap::engine::graph {
namespace {

constexpr double kBoxRelative = 1e-3;   // box coordinates: max |a - b| / max |b|
constexpr double kScoreAbsolute = 1e-3;
constexpr double kMaskAbsolute = 1e-3;  // mask probabilities
constexpr double kMinIoU = 0.99;        // pasted masks after the 0.5 threshold
// A detection matches a torch row whose score is this close (and detections this close may
// come out in either order). The first edge model's 48 detections lay within 3e-4 of each other,
// neighbours 9e-8 apart, its scores within 4.5e-8 of torch's; the shipped model's scores spread
// over 0.01-0.9 and differ from torch's by up to 2.8e-6 (float32 logits summed in another order).
constexpr double kNearTie = 1e-5;

template <bool kXnnpack>
class Heads : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    Result<ModelFile> g = ModelFile::open(testing::golden_path());
    ASSERT_TRUE(g.ok()) << g.error().message << " (ctest's GraphGolden writes it)";
    golden_ = std::make_unique<ModelFile>(std::move(*g));
    Result<testing::HeadOptions> options = testing::golden_head_options(*golden_);
    ASSERT_TRUE(options.ok()) << options.error().message;
    if (kXnnpack) {
      Result<ops::xnn::ThreadPool> pool = ops::xnn::ThreadPool::create(2);
      ASSERT_TRUE(pool.ok()) << pool.error().message;
      pool_ = std::make_unique<ops::xnn::ThreadPool>(std::move(*pool));
    }
    Result<testing::SegmentationNetwork> n = testing::build_segmentation(pool_.get(), *options);
    ASSERT_TRUE(n.ok()) << n.error().message;
    net_ = std::make_unique<testing::SegmentationNetwork>(std::move(*n));
    const Graph& graph = net_->graph;
    std::printf("%zu steps; %s\n", graph.steps(), graph.report().substr(0, graph.report().find('\n')).c_str());
    ASSERT_TRUE(testing::load_nhwc(*golden_, "seg.view0.input", graph.tensor(net_->features.image)).ok());
    Status run = graph.run();
    ASSERT_TRUE(run.ok()) << run.error().message;
    match_detections();
  }
  static void TearDownTestSuite() {
    net_.reset();
    pool_.reset();
    golden_.reset();
    match_.clear();
  }
  void SetUp() override {
    if (!net_ || !golden_) GTEST_FAIL() << "the graph was not built or run";
  }

  static Tensor golden(const std::string& what) {
    Result<Tensor> t = golden_->tensor("seg.view0." + what);
    EXPECT_TRUE(t.ok()) << t.error().message;
    return t.ok() ? *t : Tensor{};
  }
  static int detections() { return *net_->graph.tensor(net_->detections.count).as<const int32_t>(); }

  // Max |a - b| over the four coordinates of two boxes.
  static double box_distance(const float* a, const float* b) {
    double d = 0;
    for (int c = 0; c < 4; ++c) d = std::max(d, std::abs(double{a[c]} - b[c]));
    return d;
  }

  // match_[i]: the torch row of C++ detection i (same label, box and score within the bounds,
  // torch score within kNearTie of the C++ one), or -1.
  static void match_detections() {
    const Tensor want_boxes = golden("det.boxes"), want_scores = golden("det.scores"), want_labels = golden("det.labels");
    const int m = static_cast<int>(want_scores.shape[0]), n = detections();
    const float* rb = want_boxes.as<const float>();
    const float* rs = want_scores.as<const float>();
    const int32_t* rl = want_labels.as<const int32_t>();
    const float* gb = net_->graph.tensor(net_->detections.boxes).as<const float>();
    const float* gs = net_->graph.tensor(net_->detections.scores).as<const float>();
    const int32_t* gl = net_->graph.tensor(net_->detections.labels).as<const int32_t>();
    max_box_ = 0;
    for (int64_t i = 0; i < 4 * int64_t{m}; ++i) max_box_ = std::max(max_box_, std::abs(double{rb[i]}));
    match_.assign(static_cast<size_t>(n), -1);
    std::vector<bool> taken(static_cast<size_t>(m));
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < m && match_[static_cast<size_t>(i)] < 0; ++j) {
        const double d = box_distance(gb + 4 * i, rb + 4 * j);
        if (!taken[static_cast<size_t>(j)] && gl[i] == rl[j] && d <= kBoxRelative * max_box_ &&
            std::abs(double{gs[i]} - rs[j]) <= kNearTie) {
          match_[static_cast<size_t>(i)] = j;
          taken[static_cast<size_t>(j)] = true;
        }
      }
  }

  // Why detection i found no torch row: the torch row of its label with the nearest box, and
  // how far its box and score are.
  static std::string nearest_torch_row(int i) {
    const Tensor want_boxes = golden("det.boxes"), want_scores = golden("det.scores"), want_labels = golden("det.labels");
    const float* gb = net_->graph.tensor(net_->detections.boxes).as<const float>();
    const float* gs = net_->graph.tensor(net_->detections.scores).as<const float>();
    const int32_t* gl = net_->graph.tensor(net_->detections.labels).as<const int32_t>();
    int best = -1;
    double best_d = 0;
    for (int j = 0; j < static_cast<int>(want_scores.shape[0]); ++j) {
      if (want_labels.as<const int32_t>()[j] != gl[i]) continue;
      const double d = box_distance(gb + 4 * i, want_boxes.as<const float>() + 4 * j);
      if (best < 0 || d < best_d) best = j, best_d = d;
    }
    if (best < 0) return "torch has no detection of label " + std::to_string(gl[i]);
    return "nearest torch row of label " + std::to_string(gl[i]) + ": " + std::to_string(best) + ", box " +
           std::to_string(best_d) + " away (bound " + std::to_string(kBoxRelative * max_box_) + "), score " +
           std::to_string(want_scores.as<const float>()[best]) + " (" +
           std::to_string(std::abs(double{gs[i]} - want_scores.as<const float>()[best])) + " away)" +
           (match_taken(best) ? ", already matched" : "");
  }
  static bool match_taken(int j) { return std::find(match_.begin(), match_.end(), j) != match_.end(); }

  static inline std::unique_ptr<ModelFile> golden_;
  static inline std::unique_ptr<ops::xnn::ThreadPool> pool_;
  static inline std::unique_ptr<testing::SegmentationNetwork> net_;
  static inline std::vector<int> match_;
  static inline double max_box_ = 0;

 public:
  void same_detections();
  void mask_probabilities();
  void part_masks();
};

template <bool kXnnpack>
void Heads<kXnnpack>::same_detections() {
  const Tensor want_scores = golden("det.scores"), want_boxes = golden("det.boxes");
  const int n = detections();
  ASSERT_GT(want_scores.shape[0], 0) << "the golden view has no detections to compare";
  ASSERT_EQ(n, want_scores.shape[0]);
  const float* gb = net_->graph.tensor(net_->detections.boxes).as<const float>();
  const float* gs = net_->graph.tensor(net_->detections.scores).as<const float>();
  double box_diff = 0, score_diff = 0;
  int moved = 0;
  for (int i = 0; i < n; ++i) {
    const int j = match_[static_cast<size_t>(i)];
    ASSERT_GE(j, 0) << "detection " << i << " (score " << gs[i] << ") is not among torch's near-tied rows; "
                    << nearest_torch_row(i);
    box_diff = std::max(box_diff, box_distance(gb + 4 * i, want_boxes.as<const float>() + 4 * j));
    score_diff = std::max(score_diff, std::abs(double{gs[i]} - want_scores.as<const float>()[j]));
    moved += j != i;
  }
  std::printf("%-34s max|a-b| %.3g  max|b| %.3g  relative %.3g  (%d of %d rows swapped within near-ties)\n",
              "seg.view0.det.boxes", box_diff, max_box_, box_diff / max_box_, moved, n);
  std::printf("%-34s max|a-b| %.3g\n", "seg.view0.det.scores", score_diff);
  EXPECT_LE(score_diff, kScoreAbsolute);
  EXPECT_LE(moved, n / 4);
}

template <bool kXnnpack>
void Heads<kXnnpack>::mask_probabilities() {
  const Tensor want = golden("det.masks");
  const int n = detections();
  ASSERT_EQ(n, want.shape[0]);
  const int64_t per = want.shape[1] * want.shape[2];
  const float* got = net_->graph.tensor(net_->mask_probs).as<const float>();
  double diff = 0;
  for (int i = 0; i < n; ++i) {
    const int j = match_[static_cast<size_t>(i)];
    ASSERT_GE(j, 0);
    for (int64_t p = 0; p < per; ++p)
      diff = std::max(diff, std::abs(double{got[i * per + p]} - want.as<const float>()[j * per + p]));
  }
  std::printf("%-34s max|a-b| %.3g\n", "seg.view0.det.masks", diff);
  EXPECT_LE(diff, kMaskAbsolute);
}

// The part masks against torch's detections pasted by detect::paste_mask (which matches
// torchvision's paste_masks_in_image pixel for pixel, detect/README.md): the same detections
// kept, each mask with IoU >= 0.99; and the first part's crop square is the golden pose input's.
template <bool kXnnpack>
void Heads<kXnnpack>::part_masks() {
  const Tensor want_boxes = golden("det.boxes"), want_masks = golden("det.masks");
  const Graph& g = net_->graph;
  const Tensor& masks = g.tensor(net_->parts.masks);
  const int h = static_cast<int>(masks.shape[1]), w = static_cast<int>(masks.shape[2]);
  const int parts = *g.tensor(net_->parts.count).as<const int32_t>();
  const int32_t* row = g.tensor(net_->parts.detection).as<const int32_t>();
  const int m = static_cast<int>(want_masks.shape[1]);
  const size_t plane = static_cast<size_t>(h) * static_cast<size_t>(w);
  const int size = static_cast<int>(g.tensor(net_->features.image).shape[1]);
  std::vector<uint8_t> ref(plane);
  // torch's part list: its detections in order, the non-empty pasted masks, up to max_parts
  std::vector<int> torch_rows;
  for (int j = 0; j < want_boxes.shape[0] && torch_rows.size() < static_cast<size_t>(masks.shape[0]); ++j) {
    const auto* b = want_boxes.as<const detect::Box>() + j;
    detect::paste_mask(want_masks.as<const float>() + static_cast<size_t>(j * m * m), m,
                       detect::box_to_view(*b, size, h, w), h, w, kMaskThreshold, ref.data());
    if (std::count(ref.begin(), ref.end(), detect::kMaskInside) > 0) torch_rows.push_back(j);
  }
  ASSERT_GT(parts, 0);
  ASSERT_EQ(static_cast<size_t>(parts), torch_rows.size());
  double min_iou = 1;
  for (int k = 0; k < parts; ++k) {
    const int j = match_[static_cast<size_t>(row[k])];
    ASSERT_GE(j, 0);
    EXPECT_NE(std::find(torch_rows.begin(), torch_rows.end(), j), torch_rows.end()) << "part " << k;
    detect::paste_mask(want_masks.as<const float>() + static_cast<size_t>(j * m * m), m,
                       detect::box_to_view(want_boxes.as<const detect::Box>()[j], size, h, w), h, w, kMaskThreshold,
                       ref.data());
    const uint8_t* got = masks.as<const uint8_t>() + static_cast<size_t>(k) * plane;
    size_t both = 0, either = 0;
    for (size_t p = 0; p < plane; ++p) {
      both += got[p] != 0 && ref[p] != 0;
      either += got[p] != 0 || ref[p] != 0;
    }
    const double iou = either ? static_cast<double>(both) / static_cast<double>(either) : 1.0;
    min_iou = std::min(min_iou, iou);
    EXPECT_GE(iou, kMinIoU) << "part " << k;
  }
  std::printf("%-34s %d masks at %d x %d, min IoU %.6f\n", "seg.det.part_masks", parts, h, w, min_iou);
  // pose.crop_box (u, v, side): crop.mask_box of torch's first part mask, when it posed detections
  const nlohmann::json& view = golden_->meta()["golden"]["views"][0];
  if (view.value("pose_source", "") != "detections") return;
  Result<Tensor> crop_box = golden_->tensor("pose.view0.crop_box");
  ASSERT_TRUE(crop_box.ok()) << crop_box.error().message;
  const double context = golden_->config()["pose"]["crop_context"].get<double>();
  detect::CropBox box;
  ASSERT_TRUE(detect::mask_box(masks.as<const uint8_t>(), h, w, context, &box));
  const float* want = crop_box->as<const float>();
  EXPECT_NEAR(box.u, want[0], 1e-3);
  EXPECT_NEAR(box.v, want[1], 1e-3);
  EXPECT_NEAR(box.side, want[2], 1e-3);
}

using GraphDetection = Heads<false>;
using GraphDetectionXnnpack = Heads<true>;

TEST_F(GraphDetection, DetectionsMatchTorch) { same_detections(); }
TEST_F(GraphDetection, MaskProbabilitiesMatchTorch) { mask_probabilities(); }
TEST_F(GraphDetection, PartMasksMatchTorch) { part_masks(); }
TEST_F(GraphDetectionXnnpack, DetectionsMatchTorch) { same_detections(); }
TEST_F(GraphDetectionXnnpack, MaskProbabilitiesMatchTorch) { mask_probabilities(); }
TEST_F(GraphDetectionXnnpack, PartMasksMatchTorch) { part_masks(); }

}  // namespace
}  // namespace dfgap::engine::graph
