// The float graph against PyTorch: SegmentationNet.features of the shipped model on the golden
// input (tests/fixtures/tiny/test-seen, view 0) written by dfgap.golden, compared stage by stage.
#include "model/engine/graph/segmentation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "model/engine/graph/golden.h"
#include "model/engine/graph/test_network.h"
#include "model/engine/ops/activation.h"

namespace dfgap::engine::graph {
namespace {

constexpr double kMaxRelative = 1e-3;  // max |a - b| / max |b| per tensor (the task's bound)

// Built and run once on the golden input for every test of a suite: on the reference kernels, or
// with the convolutions on XNNPACK (two threads).
template <bool kXnnpack>
class Parity : public ::testing::Test {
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
    Result<testing::SegmentationNetwork> n = testing::build_segmentation(pool_.get());
    ASSERT_TRUE(n.ok()) << n.error().message;
    net_ = std::make_unique<testing::SegmentationNetwork>(std::move(*n));
    const Graph& graph = net_->graph;
    std::printf("%zu steps; %s\n", graph.steps(), graph.report().substr(0, graph.report().find('\n')).c_str());
    ASSERT_TRUE(testing::load_nhwc(*golden_, "seg.view0.input", graph.tensor(net_->features.image)).ok());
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

  static void expect_parity(const std::string& name, const Result<testing::Parity>& p) {
    ASSERT_TRUE(p.ok()) << p.error().message;
    std::printf("%-34s max|a-b| %.3g  max|b| %.3g  relative %.3g\n", name.c_str(), p->max_abs_diff, p->max_abs_want,
                p->relative());
    EXPECT_LE(p->relative(), kMaxRelative) << name;
  }
  void expect_nhwc(const char* what, TensorId id) {
    const std::string name = std::string("seg.view0.") + what;
    expect_parity(name, testing::compare_nhwc(*golden_, name, net_->graph.tensor(id)));
  }

  static inline std::unique_ptr<ModelFile> golden_;
  static inline std::unique_ptr<ops::xnn::ThreadPool> pool_;
  static inline std::unique_ptr<testing::SegmentationNetwork> net_;

 public:
  void backbone();
  void mixture();
  void pyramid();
  void proposals();
};

template <bool kXnnpack>
void Parity<kXnnpack>::backbone() {
  expect_nhwc("backbone.global_pool4", net_->features.global_pool4);
  expect_nhwc("backbone.stride4", net_->features.stride4);
  expect_nhwc("backbone.stride8", net_->features.stride8);
}

template <bool kXnnpack>
void Parity<kXnnpack>::mixture() {
  const MixtureOutputs& m = net_->features.mixture;
  ASSERT_TRUE(net_->features.has_mixture);
  const Graph& g = net_->graph;
  for (auto [what, id] : {std::pair{"mpm.mu", m.mu}, {"mpm.sigma", m.sigma}, {"mpm.rho", m.rho}}) {
    const std::string name = std::string("seg.view0.") + what;
    expect_parity(name, testing::compare_flat(*golden_, name, g.tensor(id)));
  }
  // pi = softmax over K of the logits; the background is the map's last channel.
  const Tensor& logits = g.tensor(m.pi_logits);
  std::vector<float> pi(static_cast<size_t>(logits.shape.elements()));
  const Tensor pi_t{DType::kF32, logits.shape, pi.data(), {}};
  ASSERT_TRUE(ops::softmax_ref(logits, pi_t).ok());
  expect_parity("seg.view0.mpm.pi", testing::compare_nhwc(*golden_, "seg.view0.mpm.pi", pi_t));
  const Tensor& map = g.tensor(m.map);
  const int64_t k1 = map.shape[3], pixels = map.shape.elements() / k1;
  std::vector<float> bg(static_cast<size_t>(pixels));
  for (int64_t i = 0; i < pixels; ++i) bg[static_cast<size_t>(i)] = map.as<const float>()[i * k1 + k1 - 1];
  const Tensor bg_t{DType::kF32, Shape{1, map.shape[1], map.shape[2], 1}, bg.data(), {}};
  expect_parity("seg.view0.mpm.background", testing::compare_nhwc(*golden_, "seg.view0.mpm.background", bg_t));
}

template <bool kXnnpack>
void Parity<kXnnpack>::pyramid() {
  expect_nhwc("pyramid.p2", net_->features.p2);
  expect_nhwc("pyramid.p3", net_->features.p3);
  expect_nhwc("pyramid.p4", net_->features.p4);
  expect_nhwc("pyramid.p5", net_->features.p5);
}

// The proposals are a selection (top-n, NMS): the same set of boxes, each within the bound of
// its torch counterpart, in torch's order except among near-ties. torch's topk and sort order
// equal scores arbitrarily (detect/README.md), and scores 1e-7 apart may swap between two float
// implementations; measured here: two adjacent pairs, one tied exactly, one 1.2e-7 apart.
template <bool kXnnpack>
void Parity<kXnnpack>::proposals() {
  constexpr double kNearTie = 1e-6;
  const Graph& g = net_->graph;
  const int32_t n = *g.tensor(net_->rpn.count).as<const int32_t>();
  Result<Tensor> want = golden_->tensor("seg.view0.rpn.proposals");
  ASSERT_TRUE(want.ok()) << want.error().message;
  ASSERT_EQ(n, want->shape[0]);
  const float *got = g.tensor(net_->rpn.boxes).as<const float>(), *ref = want->as<const float>();
  const float* score = g.tensor(net_->rpn.scores).as<const float>();
  double max_ref = 0;
  for (int64_t i = 0; i < 4 * int64_t{n}; ++i) max_ref = std::max(max_ref, std::abs(double{ref[i]}));
  auto row_diff = [&](int i, int j) {
    double d = 0;
    for (int c = 0; c < 4; ++c) d = std::max(d, std::abs(double{got[4 * i + c]} - ref[4 * j + c]));
    return d;
  };
  std::vector<bool> taken(static_cast<size_t>(n));
  double max_diff = 0;
  int moved = 0;
  for (int i = 0; i < n; ++i) {
    int match = -1;
    for (int j = 0; j < n && match < 0; ++j)
      if (!taken[static_cast<size_t>(j)] && std::abs(double{score[i]} - score[j]) <= kNearTie &&
          row_diff(i, j) <= kMaxRelative * max_ref)
        match = j;
    ASSERT_GE(match, 0) << "proposal " << i << " (score " << score[i] << ") is not among torch's near-tied rows";
    taken[static_cast<size_t>(match)] = true;
    max_diff = std::max(max_diff, row_diff(i, match));
    moved += match != i;
  }
  std::printf("%-34s max|a-b| %.3g  max|b| %.3g  relative %.3g  (%d of %d rows swapped within near-ties)\n",
              "seg.view0.rpn.proposals", max_diff, max_ref, max_diff / max_ref, moved, n);
  EXPECT_LE(moved, 8);
}

using GraphSegmentation = Parity<false>;
using GraphSegmentationXnnpack = Parity<true>;

TEST_F(GraphSegmentation, BackboneMatchesTorch) { backbone(); }
TEST_F(GraphSegmentation, MixtureMatchesTorch) { mixture(); }
TEST_F(GraphSegmentation, PyramidMatchesTorch) { pyramid(); }
TEST_F(GraphSegmentation, RpnProposalsMatchTorch) { proposals(); }
TEST_F(GraphSegmentationXnnpack, BackboneMatchesTorch) { backbone(); }
TEST_F(GraphSegmentationXnnpack, MixtureMatchesTorch) { mixture(); }
TEST_F(GraphSegmentationXnnpack, PyramidMatchesTorch) { pyramid(); }
TEST_F(GraphSegmentationXnnpack, RpnProposalsMatchTorch) { proposals(); }

// The plan must reuse memory (far below the sum of all buffers) and cannot beat its lower bound.
TEST_F(GraphSegmentation, ArenaReusesMemory) {
  const ArenaPlan& p = net_->graph.plan();
  size_t sum = 0;
  for (size_t b : p.bytes) sum += b;
  EXPECT_GE(p.arena_bytes, p.peak_bytes);
  EXPECT_LT(p.arena_bytes, sum / 2);
  std::printf("arena %zu bytes, peak %zu, sum of buffers %zu\n", p.arena_bytes, p.peak_bytes, sum);
}

}  // namespace
}  // namespace dfgap::engine::graph
