#include "model/engine/ops/conv2d.h"

#include <gtest/gtest.h>

#include "model/engine/ops/test_util.h"

namespace dfgap::engine::ops {
namespace {

using testing::Owned;
using testing::TorchFixtures;

Conv2dParams params(int stride, int pad, int dilation, int groups, bool relu = false) {
  Conv2dParams p;
  p.stride_h = p.stride_w = stride;
  p.pad_top = p.pad_bottom = p.pad_left = p.pad_right = pad;
  p.dilation_h = p.dilation_w = dilation;
  p.groups = groups;
  p.relu = relu;
  return p;
}

void expect_matches_torch(const std::string& key, const Conv2dParams& p, bool bias) {
  const TorchFixtures& f = TorchFixtures::get();
  Owned<float> x = f.tensor(key + "/x"), w = f.tensor(key + "/w"), want = f.tensor(key + "/y");
  Owned<float> b = bias ? f.tensor(key + "/b") : Owned<float>(Shape{1});
  Owned<float> y(want.t.shape, -7.0f);
  Status s = conv2d_ref(p, x.t, w.t, bias ? &b.t : nullptr, y.t);
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_TRUE(testing::all_close(y.data, want.data, 1e-5, 1e-5)) << key;
}

TEST(Conv2dRef, MatchesTorchStride2Padding) { expect_matches_torch("conv_s2", params(2, 1, 1, 1), true); }
TEST(Conv2dRef, MatchesTorchGroupsDilation) {
  expect_matches_torch("conv_groups_dil", params(1, 2, 2, 2), false);
}
TEST(Conv2dRef, MatchesTorchDepthwiseRelu) {
  expect_matches_torch("conv_depthwise", params(1, 1, 1, 8, true), true);
}
TEST(Conv2dRef, MatchesTorchPointwise) { expect_matches_torch("conv_1x1", params(1, 0, 1, 1), true); }
TEST(Conv2dRef, MatchesTorchPatchEmbedding) { expect_matches_torch("conv_patch", params(14, 0, 1, 1), true); }

TEST(Conv2dRef, RefusesMismatchedViewsByName) {
  Owned<float> x(Shape{1, 5, 5, 6}), w(Shape{4, 3, 3, 3}), y(Shape{1, 5, 5, 4});
  Status s = conv2d_ref(params(1, 1, 1, 1), x.t, w.t, nullptr, y.t);  // needs 6 in channels per group
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("input channels per group"), std::string::npos) << s.error().message;
  EXPECT_TRUE(conv2d_ref(params(1, 1, 1, 2), x.t, w.t, nullptr, y.t).ok());
  Owned<float> wrong(Shape{1, 3, 3, 4});
  s = conv2d_ref(params(1, 1, 1, 2), x.t, w.t, nullptr, wrong.t);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("[1, 5, 5, 4]"), std::string::npos) << s.error().message;
}

}  // namespace
}  // namespace dfgap::engine::ops
