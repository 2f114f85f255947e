#include "model/engine/graph/backend.h"

#include <algorithm>
#include <atomic>
#include <optional>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "model/engine/graph/golden.h"
#include "model/engine/graph/layers.h"
#include "model/engine/ops/channel_roll.h"

namespace dfgap::engine::graph {
namespace {

// Layers need a weight block; these steps read none of it.
const WeightBlock& shipped_weights() {
  static const WeightBlock block = [] {
    Result<ModelFile> file = ModelFile::open(testing::weights_path());
    EXPECT_TRUE(file.ok()) << file.error().message;
    Result<WeightBlock> w = WeightBlock::load(std::move(*file));
    EXPECT_TRUE(w.ok()) << w.error().message;
    return std::move(*w);
  }();
  return block;
}

// A graph of one row-parallel step over `rows` rows of a [rows] output, on `pool` (or none).
struct OneStep {
  Graph graph;
  TensorId out = -1;
};

Result<OneStep> one_step(const ops::xnn::ThreadPool* pool, int64_t rows, RowRangeKernel kernel) {
  GraphBuilder b;
  OneStep s;
  Layers l{b, shipped_weights(), pool};
  const TensorId in = b.input("in", Shape{1});
  s.out = b.tensor("out", Shape{rows});
  add_row_parallel_step(l, "rows", {in}, {s.out}, rows, std::move(kernel));
  b.output(s.out);
  Result<Graph> g = b.build(0, 0);
  if (!g) return g.error();
  s.graph = std::move(*g);
  return s;
}

// Every row written exactly once, whatever the thread count, and ranges were split on 2 threads.
TEST(RowParallelStep, CoversEveryRowOnceOnAnyPool) {
  for (size_t threads : {0u, 1u, 2u}) {
    std::optional<ops::xnn::ThreadPool> pool;
    if (threads > 0) {
      Result<ops::xnn::ThreadPool> p = ops::xnn::ThreadPool::create(threads);
      ASSERT_TRUE(p.ok()) << p.error().message;
      pool.emplace(std::move(*p));
    }
    for (int64_t rows : {int64_t{1}, int64_t{7}, int64_t{1000}}) {
      TensorId out = -1;
      std::atomic<int> ranges{0};
      Result<OneStep> s = one_step(pool ? &*pool : nullptr, rows, [&](std::span<const Tensor> v, int64_t b, int64_t e) {
        ++ranges;
        float* y = v[static_cast<size_t>(out)].as<float>();
        for (int64_t i = b; i < e; ++i) y[i] += static_cast<float>(i + 1);
        return Status::Ok();
      });
      ASSERT_TRUE(s.ok()) << s.error().message;
      out = s->out;
      const Tensor y = s->graph.tensor(out);
      std::fill(y.as<float>(), y.as<float>() + rows, 0.0f);
      ASSERT_TRUE(s->graph.run().ok());
      for (int64_t i = 0; i < rows; ++i) ASSERT_EQ(y.as<float>()[i], static_cast<float>(i + 1)) << "row " << i;
      if (threads == 2 && rows == 1000) {
        EXPECT_GT(ranges.load(), 1);
      }
      if (threads < 2) {
        EXPECT_EQ(ranges.load(), 1);
      }
    }
  }
}

TEST(RowParallelStep, AFailingRangeFailsTheStepWithItsError) {
  Result<ops::xnn::ThreadPool> pool = ops::xnn::ThreadPool::create(2);
  ASSERT_TRUE(pool.ok()) << pool.error().message;
  Result<OneStep> s = one_step(&*pool, 100, [](std::span<const Tensor>, int64_t b, int64_t e) {
    if (b <= 50 && 50 < e) return Status(Error{"row 50 is bad"});
    return Status::Ok();
  });
  ASSERT_TRUE(s.ok()) << s.error().message;
  Status st = s->graph.run();
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("row 50 is bad"), std::string::npos) << st.error().message;
  EXPECT_NE(st.error().message.find("rows"), std::string::npos) << st.error().message;
}

// Split into ranges, the roll writes what the whole roll writes.
TEST(ChannelRollRows, RangesComposeToTheWholeRoll) {
  const Shape s{2, 5, 4, 9};
  std::vector<float> x(static_cast<size_t>(s.elements()) + 16), whole(x.size()), parts(x.size());
  for (size_t i = 0; i < x.size(); ++i) x[i] = static_cast<float>(i);
  const Tensor xt{DType::kF32, s, x.data(), {}}, wt{DType::kF32, s, whole.data(), {}}, pt{DType::kF32, s, parts.data(), {}};
  for (ops::RollAxis axis : {ops::RollAxis::kH, ops::RollAxis::kW}) {
    ASSERT_TRUE(ops::channel_roll_ref(xt, axis, -1, wt).ok());
    for (auto [b, e] : {std::pair{0, 3}, std::pair{3, 4}, std::pair{4, 10}})
      ASSERT_TRUE(ops::channel_roll_rows(xt, axis, -1, pt, b, e).ok());
    EXPECT_EQ(parts, whole);
  }
  EXPECT_FALSE(ops::channel_roll_rows(xt, ops::RollAxis::kH, 1, pt, 0, 11).ok());
  EXPECT_FALSE(ops::channel_roll_rows(xt, ops::RollAxis::kH, 1, pt, 4, 3).ok());
}

}  // namespace
}  // namespace dfgap::engine::graph
