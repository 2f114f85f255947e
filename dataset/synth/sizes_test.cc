// Objects are built at life size: the categories keep the proportions of the products they model
// (a refrigerator about ten remotes), which a benchmark at metric scale needs to teach depth.
#include "dataset/synth/sizes.h"

#include <map>

#include <gtest/gtest.h>

#include "dataset/synth/categories.h"

namespace dfgap::synth {
namespace {

TEST(Sizes, CategoriesKeepRealProportions) {
  const auto sizes = measure_sizes(100, 1);
  ASSERT_EQ(sizes.size(), buildable_categories().size());
  std::map<std::string, CategorySizes> by;
  for (const auto& s : sizes) by[s.category] = s;
  const double ratio = by.at("Refrigerator").diagonal.median / by.at("Remote").diagonal.median;
  EXPECT_GE(ratio, 7.0);
  EXPECT_LE(ratio, 14.0);
  // Every category between a remote and a refrigerator: nothing built at another unit.
  for (const auto& s : sizes) {
    EXPECT_GE(s.diagonal.min, 0.1) << s.category;
    EXPECT_LE(s.diagonal.max, 2.6) << s.category;
    EXPECT_LE(s.diagonal.min, s.diagonal.median) << s.category;
    EXPECT_LE(s.diagonal.median, s.diagonal.max) << s.category;
  }
  // A few fixed product norms: the 60 cm kitchen-appliance module, table height.
  EXPECT_NEAR(by.at("Dishwasher").width.median, 0.6, 0.05);
  EXPECT_NEAR(by.at("WashingMachine").width.median, 0.6, 0.05);
  EXPECT_GE(by.at("Table").height.min, 0.68);
  EXPECT_LE(by.at("Table").height.max, 0.82);
}

}  // namespace
}  // namespace dfgap::synth
