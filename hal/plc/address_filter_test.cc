#include "hal/plc/address_filter.h"

#include <gtest/gtest.h>

namespace dfgap::plc {
namespace {

constexpr uint32_t ip(uint32_t a, uint32_t b, uint32_t c, uint32_t d) { return a << 24 | b << 16 | c << 8 | d; }

TEST(AddressFilter, HostsAndNetworks) {
  auto f = AddressFilter::parse({"127.0.0.1", "10.1.0.0/16"});
  ASSERT_TRUE(f.ok()) << f.error().message;
  EXPECT_TRUE(f->admits(ip(127, 0, 0, 1)));
  EXPECT_FALSE(f->admits(ip(127, 0, 0, 2)));
  EXPECT_TRUE(f->admits(ip(10, 1, 200, 3)));
  EXPECT_FALSE(f->admits(ip(10, 2, 0, 1)));
  auto any = AddressFilter::parse({});
  ASSERT_TRUE(any.ok());
  EXPECT_TRUE(any->admits(ip(192, 168, 1, 1)));
  auto all = AddressFilter::parse({"0.0.0.0/0"});
  ASSERT_TRUE(all.ok());
  EXPECT_TRUE(all->admits(ip(8, 8, 8, 8)));
}

TEST(AddressFilter, BadEntriesNameTheEntry) {
  for (const char* bad : {"localhost", "10.0.0.0/33", "10.0.0.0/", "10.0.0.0/8x", "::1"}) {
    auto f = AddressFilter::parse({bad});
    ASSERT_FALSE(f.ok()) << bad;
    EXPECT_NE(f.error().message.find(bad), std::string::npos) << f.error().message;
  }
}

}  // namespace
}  // namespace dfgap::plc
