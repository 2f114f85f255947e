#include "model/engine/ops/attention.h"

#include <gtest/gtest.h>

#include "model/engine/ops/activation.h"
#include "model/engine/ops/elementwise.h"
#include "model/engine/ops/linear.h"
#include "model/engine/ops/normalization.h"
#include "model/engine/ops/test_util.h"

namespace dfgap::engine::ops {
namespace {

using testing::Owned;

Owned<float> block(const std::string& k) { return testing::TorchFixtures::get().tensor("vit_block/" + k); }

TEST(AttentionRef, ProductsMatchVitAttention) {
  Owned<float> qkv = block("qkv"), want = block("attention");
  Owned<float> out(want.t.shape), scratch(Shape{7 + 6});
  ASSERT_TRUE(attention_ref(qkv.t, 4, scratch.t, out.t).ok());
  EXPECT_TRUE(testing::all_close(out.data, want.data, 1e-5, 1e-6));
}

// The whole pre-norm block of vit.py (LN, qkv, attention, proj, LayerScale, residual, LN, MLP
// with exact GELU, LayerScale, residual) composed from the reference kernels.
TEST(AttentionRef, ComposedVitBlockMatchesTorch) {
  Owned<float> x = block("x"), want = block("y");
  const Shape tokens{2, 7, 24};
  Owned<float> n1(tokens), qkv(Shape{2, 7, 72}), att(tokens), proj(tokens), h(tokens), n2(tokens);
  Owned<float> hidden(Shape{2, 7, 48}), act(Shape{2, 7, 48}), mlp(tokens), y(tokens), scratch(Shape{13});
  auto lin = [](const Owned<float>& in, const std::string& name, Owned<float>& out) {
    Owned<float> w = block(name + ".weight"), b = block(name + ".bias");
    ASSERT_TRUE(linear_ref(in.t, w.t, &b.t, out.t).ok()) << name;
  };
  auto ln = [](const Owned<float>& in, const std::string& name, Owned<float>& out) {
    Owned<float> g = block(name + ".weight"), b = block(name + ".bias");
    ASSERT_TRUE(layernorm_ref(in.t, g.t, b.t, 1e-6f, out.t).ok()) << name;
  };
  auto residual = [](const Owned<float>& base, Owned<float>& branch, const std::string& gamma, Owned<float>& out) {
    Owned<float> g = block(gamma);
    ASSERT_TRUE(multiply_ref(branch.t, g.t, branch.t).ok());
    ASSERT_TRUE(add_ref(base.t, branch.t, out.t).ok());
  };
  ln(x, "norm1", n1);
  lin(n1, "attn.qkv", qkv);
  EXPECT_TRUE(testing::all_close(qkv.data, block("qkv").data, 1e-5, 1e-5));
  ASSERT_TRUE(attention_ref(qkv.t, 4, scratch.t, att.t).ok());
  lin(att, "attn.proj", proj);
  residual(x, proj, "ls1.gamma", h);
  ln(h, "norm2", n2);
  lin(n2, "fc1", hidden);
  ASSERT_TRUE(gelu_ref(hidden.t, act.t).ok());
  lin(act, "fc2", mlp);
  residual(h, mlp, "ls2.gamma", y);
  EXPECT_TRUE(testing::all_close(y.data, want.data, 1e-5, 1e-5));
}

// The pose ViT's sizes (65 tokens, 3 heads of 64) and odd ones, two batch rows.
TEST(Attention, MatchesTheReference) {
  std::mt19937 rng(11);
  struct Case {
    int64_t tokens, dim;
    int heads;
  };
  for (const Case& c : {Case{65, 192, 3}, Case{7, 24, 4}, Case{1, 8, 2}, Case{33, 60, 5}}) {
    Owned<float> qkv(Shape{2, c.tokens, 3 * c.dim}), want(Shape{2, c.tokens, c.dim}), got(want.t.shape);
    testing::fill_uniform(qkv, rng, -2.0, 2.0);
    Owned<float> ref_scratch(Shape{c.tokens + c.dim / c.heads}), scratch(Shape{c.tokens * c.tokens});
    ASSERT_TRUE(attention_ref(qkv.t, c.heads, ref_scratch.t, want.t).ok());
    ASSERT_TRUE(attention(qkv.t, c.heads, scratch.t, got.t).ok());
    EXPECT_TRUE(testing::all_close(got.data, want.data, 1e-5, 1e-6)) << c.tokens << " tokens, " << c.heads << " heads";
  }
  Owned<float> qkv = block("qkv"), want = block("attention");
  Owned<float> out(want.t.shape), scratch(Shape{7 * 7});
  ASSERT_TRUE(attention(qkv.t, 4, scratch.t, out.t).ok());
  EXPECT_TRUE(testing::all_close(out.data, want.data, 1e-5, 1e-6));
}

TEST(Attention, RefusesAScratchShorterThanOneHeadsScores) {
  Owned<float> qkv(Shape{1, 5, 24}), out(Shape{1, 5, 8}), scratch(Shape{24});
  Status s = attention(qkv.t, 2, scratch.t, out.t);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("want 25"), std::string::npos) << s.error().message;
}

TEST(AttentionRef, RefusesHeadsThatDoNotSplitAndShortScratch) {
  Owned<float> qkv(Shape{1, 3, 24}), out(Shape{1, 3, 8}), scratch(Shape{3});
  EXPECT_FALSE(attention_ref(qkv.t, 3, scratch.t, out.t).ok());  // 8 / 3
  Status s = attention_ref(qkv.t, 2, scratch.t, out.t);           // needs 3 + 4 floats
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("scratch"), std::string::npos) << s.error().message;
}

}  // namespace
}  // namespace dfgap::engine::ops
