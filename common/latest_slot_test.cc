#include "common/latest_slot.h"

#include <array>
#include <atomic>
#include <cstdint>
#include <thread>

#include <gtest/gtest.h>

namespace dfgap {
namespace {

TEST(LatestSlot, ReaderGetsTheNewestAndCountsReplaced) {
  LatestSlot<int> slot;
  EXPECT_EQ(slot.take(), nullptr);
  slot.put(1);
  slot.put(2);
  slot.put(3);
  const int* v = slot.take();
  ASSERT_NE(v, nullptr);
  EXPECT_EQ(*v, 3);
  EXPECT_EQ(slot.replaced(), 2u);
  EXPECT_EQ(slot.take(), nullptr);
  slot.put(4);
  EXPECT_EQ(*v, 3);  // the value taken stays put while the writer goes on
  slot.put(5);
  EXPECT_EQ(*v, 3);
  EXPECT_EQ(*slot.take(), 5);
}

TEST(LatestSlot, PutWithFillsInPlaceFromTheInitialValue) {
  LatestSlot<std::array<int, 4>> slot(std::array<int, 4>{7, 7, 7, 7});
  slot.put_with([](std::array<int, 4>& v) {
    EXPECT_EQ(v[3], 7);  // the buffer as the constructor left it
    v[0] = 1;
  });
  const auto* v = slot.take();
  ASSERT_NE(v, nullptr);
  EXPECT_EQ((*v)[0], 1);
  EXPECT_EQ((*v)[1], 7);
  slot.put_with([](std::array<int, 4>& w) { w[0] = 2; });
  slot.put_with([](std::array<int, 4>& w) { w[0] = 3; });
  EXPECT_EQ(slot.replaced(), 1u);
  EXPECT_EQ((*slot.take())[0], 3);
}

TEST(LatestSlot, ConcurrentWriterNeverTearsAValue) {
  struct Pair { uint64_t a = 0, b = 0; };
  LatestSlot<Pair> slot;
  std::atomic<bool> done{false};
  std::thread writer([&] {
    for (uint64_t i = 1; i <= 200000; ++i) slot.put({i, ~i});
    done = true;
  });
  uint64_t last = 0, seen = 0;
  while (!done || slot.has_new()) {
    if (const Pair* p = slot.take()) {
      ASSERT_EQ(p->b, ~p->a);
      ASSERT_GT(p->a, last);  // never older than what was already taken
      last = p->a;
      ++seen;
    }
  }
  writer.join();
  EXPECT_EQ(last, 200000u);
  EXPECT_GT(seen, 0u);
}

}  // namespace
}  // namespace dfgap
