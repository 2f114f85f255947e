#include "model/engine/arena.h"

#include <gtest/gtest.h>

#include <cstring>

namespace dfgap::engine {
namespace {

TEST(Arena, ViewsSitAtThePlannedOffsets) {
  const std::vector<BufferRequest> buffers{{"in", 3 * 8 * 8 * 4, 0, 1}, {"mid", 16 * 4 * 4 * 4, 1, 2},
                                           {"out", 10 * 4, 2, 3}};
  auto plan = plan_arena(buffers);
  ASSERT_TRUE(plan);
  auto arena = Arena::create(*plan);
  ASSERT_TRUE(arena) << arena.error().message;
  EXPECT_EQ(arena->bytes(), plan->arena_bytes);
  EXPECT_EQ(reinterpret_cast<uintptr_t>(arena->data()) % 64, 0u);
  auto in = arena->view(0, DType::kF32, Shape{1, 8, 8, 3});
  auto mid = arena->view(1, DType::kF32, Shape{1, 4, 4, 16});
  auto out = arena->view(2, DType::kF32, Shape{1, 10});
  ASSERT_TRUE(in && mid && out);
  for (size_t i = 0; i < 3; ++i) {
    const Tensor& t = i == 0 ? *in : i == 1 ? *mid : *out;
    EXPECT_EQ(static_cast<std::byte*>(t.data), arena->data() + plan->offsets[i]);
    EXPECT_EQ(reinterpret_cast<uintptr_t>(t.data) % 64, 0u);
  }
  // in and out are never alive together: they may share bytes; mid overlaps neither.
  std::memset(mid->data, 0x5a, mid->bytes());
  std::memset(in->data, 0, in->bytes());
  std::memset(out->data, 1, out->bytes());
  const auto* m = mid->as<const unsigned char>();
  for (size_t k = 0; k < mid->bytes(); ++k) ASSERT_EQ(m[k], 0x5a);
  // A smaller dtype fits the same buffer.
  EXPECT_TRUE(arena->view(0, DType::kI8, Shape{1, 8, 8, 3}));
}

TEST(Arena, RefusesTensorsLargerThanPlanned) {
  const std::vector<BufferRequest> buffers{{"x", 100, 0, 0}};
  auto arena = Arena::create(*plan_arena(buffers));
  ASSERT_TRUE(arena);
  auto big = arena->view(0, DType::kF32, Shape{26});
  ASSERT_FALSE(big);
  EXPECT_EQ(big.error().message, "arena: buffer 0 was planned for 100 bytes, the tensor needs 104");
  EXPECT_FALSE(arena->view(1, DType::kF32, Shape{1}));
  EXPECT_FALSE(arena->view(0, DType::kF32, Shape{-1}));
  EXPECT_FALSE(arena->view(0, DType::kF32, Shape{1ll << 40, 1ll << 40}));
}

}  // namespace
}  // namespace dfgap::engine
