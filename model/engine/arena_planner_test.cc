#include "model/engine/arena_planner.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

namespace dfgap::engine {
namespace {

TEST(ArenaPlanner, AHandCheckedPlan) {
  // Aligned sizes 128, 256, 128, 64. Largest first: b at 0; a lives with b, so after it (256);
  // c lives with b but not a, so it shares a's bytes (256); d lives only with c: 0.
  const std::vector<BufferRequest> buffers{
      {"a", 100, 0, 1}, {"b", 200, 1, 2}, {"c", 128, 2, 3}, {"d", 50, 3, 3}};
  auto plan = plan_arena(buffers);
  ASSERT_TRUE(plan) << plan.error().message;
  EXPECT_EQ(plan->offsets, (std::vector<size_t>{256, 0, 256, 0}));
  EXPECT_EQ(plan->arena_bytes, 384u);
  EXPECT_EQ(plan->peak_bytes, 384u);  // ops 1 and 2: 128 + 256
  const std::string report = plan_report(buffers, *plan, 1000);
  EXPECT_NE(report.find("arena 384 bytes, weights 1000 bytes, peak 384 bytes live at one op (4 buffers)"),
            std::string::npos)
      << report;
  EXPECT_NE(report.find("         256          100          [0, 1]  a"), std::string::npos) << report;
}

TEST(ArenaPlanner, EmptyAndZeroByteBuffers) {
  auto none = plan_arena({});
  ASSERT_TRUE(none);
  EXPECT_EQ(none->arena_bytes, 0u);
  const std::vector<BufferRequest> zero{{"z", 0, 0, 5}, {"x", 1, 0, 5}};
  auto plan = plan_arena(zero);
  ASSERT_TRUE(plan);
  EXPECT_EQ(plan->arena_bytes, 64u);
  EXPECT_EQ(plan->peak_bytes, 64u);
}

TEST(ArenaPlanner, RefusesBadLifetimesAndOverflow) {
  const std::vector<BufferRequest> backwards{{"x", 8, 3, 2}};
  auto a = plan_arena(backwards);
  ASSERT_FALSE(a);
  EXPECT_EQ(a.error().message, "arena plan: buffer 'x' lives from op 3 to op 2");
  const std::vector<BufferRequest> negative{{"y", 8, -1, 2}};
  EXPECT_FALSE(plan_arena(negative));
  const std::vector<BufferRequest> huge{{"h", SIZE_MAX / 2, 0, 1}, {"i", SIZE_MAX / 2, 0, 1}};
  auto c = plan_arena(huge);
  ASSERT_FALSE(c);
  EXPECT_NE(c.error().message.find("overflows the arena"), std::string::npos);
}

// Property: over many random graphs, buffers alive at the same op never share a byte, every
// offset is aligned, everything fits the arena, and the arena is at least the peak (computed
// here op by op, independently of the planner's sweep).
TEST(ArenaPlanner, RandomPlansNeverOverlapLiveBuffers) {
  std::mt19937 rng(1234);
  for (int trial = 0; trial < 2000; ++trial) {
    const int n = 1 + static_cast<int>(rng() % 40), ops = 1 + static_cast<int>(rng() % 30);
    std::vector<BufferRequest> buffers;
    for (int i = 0; i < n; ++i) {
      const int first = static_cast<int>(rng() % static_cast<unsigned>(ops));
      const int last = first + static_cast<int>(rng() % static_cast<unsigned>(ops - first));
      const size_t bytes = rng() % 5 == 0 ? rng() % 64 : rng() % 20000;
      buffers.push_back({std::string("t").append(std::to_string(i)), bytes, first, last});
    }
    auto plan = plan_arena(buffers);
    ASSERT_TRUE(plan);
    ASSERT_EQ(plan->offsets.size(), buffers.size());
    EXPECT_EQ(plan->arena_bytes % 64, 0u);
    for (size_t i = 0; i < buffers.size(); ++i) {
      EXPECT_EQ(plan->offsets[i] % 64, 0u);
      EXPECT_LE(plan->offsets[i] + buffers[i].bytes, plan->arena_bytes);
      for (size_t j = i + 1; j < buffers.size(); ++j) {
        const bool together = buffers[i].first_op <= buffers[j].last_op && buffers[j].first_op <= buffers[i].last_op;
        const bool share = buffers[i].bytes > 0 && buffers[j].bytes > 0 &&
                           plan->offsets[i] < plan->offsets[j] + buffers[j].bytes &&
                           plan->offsets[j] < plan->offsets[i] + buffers[i].bytes;
        ASSERT_FALSE(together && share) << "trial " << trial << ": " << i << " and " << j;
      }
    }
    size_t peak = 0;
    for (int op = 0; op < ops; ++op) {
      size_t live = 0;
      for (const BufferRequest& b : buffers)
        if (b.first_op <= op && op <= b.last_op) live += (b.bytes + 63) / 64 * 64;
      peak = std::max(peak, live);
    }
    EXPECT_EQ(plan->peak_bytes, peak);
    EXPECT_GE(plan->arena_bytes, plan->peak_bytes);
  }
}

// A chain (each op reads the previous output and writes the next), the common case: two
// buffers alive at a time, so the arena is the two largest neighbours, not the sum.
TEST(ArenaPlanner, AChainReusesMemory) {
  std::vector<BufferRequest> chain;
  for (int i = 0; i < 10; ++i) chain.push_back({std::string("x").append(std::to_string(i)), 6400, i, i + 1});
  auto plan = plan_arena(chain);
  ASSERT_TRUE(plan);
  EXPECT_EQ(plan->peak_bytes, 2 * 6400u);
  EXPECT_EQ(plan->arena_bytes, 2 * 6400u);
}

}  // namespace
}  // namespace dfgap::engine
