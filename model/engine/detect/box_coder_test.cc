#include "model/engine/detect/box_coder.h"

#include <vector>

#include <gtest/gtest.h>

#include "model/engine/detect/test_fixture.h"

namespace dfgap::engine::detect {
namespace {

using testing::Fixture;

// BoxCoder.decode_single with the RPN's and the box head's weights (20 deltas past the
// log(1000/16) cap), clip_boxes_to_image to 200 x 256 and remove_small_boxes(1e-2).
TEST(DetectBoxCoder, MatchesTorchvision) {
  Fixture fx("box_coding");
  const std::vector<Box> ref = fx.boxes("ref");
  const std::vector<float> deltas = fx.f("deltas");
  for (const auto& [name, w] : {std::pair{"rpn", kRpnBoxWeights}, std::pair{"head", kHeadBoxWeights}}) {
    std::vector<Box> decoded, clipped;
    std::vector<float> keep;
    for (size_t i = 0; i < ref.size(); ++i) {
      decoded.push_back(decode_box(ref[i], &deltas[4 * i], w));
      clipped.push_back(clip_box(decoded.back(), 200.0f, 256.0f));
      keep.push_back(box_big_enough(clipped.back(), 1e-2f) ? 1.0f : 0.0f);
    }
    const std::string n = name;
    testing::expect_near_all(testing::flatten(decoded), fx.f("decoded_" + n), 1e-4f, 1e-4f, n);
    testing::expect_near_all(testing::flatten(clipped), fx.f("clipped_" + n), 1e-4f, 1e-4f, n);
    EXPECT_EQ(keep, fx.f("keep_small_" + n)) << n;
  }
}

TEST(DetectBoxCoder, ZeroWidthReferenceStaysZeroWidthAndIsSmall) {
  const float delta[4] = {0.3f, -0.2f, 1.0f, 0.5f};
  const Box b = decode_box(Box{10, 10, 10, 20}, delta, kRpnBoxWeights);
  EXPECT_FLOAT_EQ(b.x1, 10.0f);
  EXPECT_FLOAT_EQ(b.x2, 10.0f);
  EXPECT_FALSE(box_big_enough(b, 1e-3f));
  const Box outside = clip_box(Box{-50, -40, -10, -5}, 100, 100);  // wholly outside: degenerate
  EXPECT_FALSE(box_big_enough(outside, 1e-3f));
}

}  // namespace
}  // namespace dfgap::engine::detect
