// WindowAttention against a literal C++ transcription of mmseg's ShiftWindowMSA: pad the grid
// with zero tokens, roll, partition into windows, attend with bias and mask, reverse, crop.
#include <cmath>

#include "core/error.h"
#include "engine/graph.h"
#include "engine/ops/ops.h"
#include "engine/ops/window_attention.h"
#include "engine/tuning.h"
#include "tests/device_variants.h"
#include "tests/reference_ops.h"
#include "tests/vk_test.h"

namespace vkpose::test {
namespace {

struct Case {
  int h, w, C, heads, ws, shift;
};
void PrintTo(const Case& c, std::ostream* os) {
  *os << c.h << "x" << c.w << "x" << c.C << " heads " << c.heads << " window " << c.ws << " shift " << c.shift;
}

class WindowAttentionTest : public VkTest, public ::testing::WithParamInterface<Case> {};

void expect_attention_matches(Context& ctx, const Case& c, const std::string& what) {
  const int span = 2 * c.ws - 1;
  auto x = random_floats(size_t(c.h) * c.w * c.C, 81);
  auto wqkv = random_floats(size_t(c.C) * 3 * c.C, 82, -0.5f, 0.5f);
  auto bqkv = random_floats(size_t(3 * c.C), 83);
  auto table = random_floats(size_t(span) * span * c.heads, 84, -2.f, 2.f);
  Graph g(ctx, "attention");
  Tensor tx = g.input("x", {DType::F32, {c.h, c.w, c.C}});
  Tensor tb = g.constant("bqkv", {3 * c.C}, bqkv);
  Tensor qkv = ops::matmul(g, tx, g.constant("wqkv", {c.C, 3 * c.C}, wqkv), tb);
  g.output("y", g.add1(std::make_unique<WindowAttention>(WindowAttentionParams{c.heads, c.ws, c.shift, -100.f}),
                       {qkv, tb, g.constant("table", {span * span, c.heads}, table)}));
  auto prog = g.compile();
  prog->write_input("x", x);
  prog->run();
  auto want = ref_shift_window_msa(x, wqkv, bqkv, table, c.h, c.w, c.C, c.heads, c.ws, c.shift, -100.0);
  expect_near_all(prog->output_f32("y"), want, 2e-5, 2e-5, what);
}

TEST_P(WindowAttentionTest, MatchesMmsegTranscription) { expect_attention_matches(ctx(), GetParam(), "window attention"); }

// The storage-buffer read path (tests/device_variants.h) on a shifted, padded grid.
TEST_F(VkTest, WindowAttentionOnStorageBufferReads) {
  ScopedCaps caps(ctx(), storage_reads().narrow);
  expect_attention_matches(ctx(), Case{9, 12, 16, 2, 7, 3}, "window attention, storage reads");
}

// Every variant the tuner can choose (attention_query_candidates) as the shape's choice, on a
// shifted, padded grid and on a window size that does not divide the grid.
TEST_F(VkTest, WindowAttentionEveryTuningVariant) {
  for (const Case& c : {Case{9, 12, 16, 2, 7, 3}, Case{11, 10, 24, 3, 3, 1}})
    for (AttentionQueries q : attention_query_candidates()) {
      const AttentionShape shape{c.h, c.w, c.C, c.heads, c.ws};
      ScopedCaps caps(ctx(), [&](DeviceCaps& d) { d.preferences.attention_variants[shape] = q; });
      ProblemCollection recorded(ctx());
      expect_attention_matches(ctx(), c, q == AttentionQueries::One ? "one query per invocation" : "a window row");
      // The shape set above is the one the op looked its variant up by.
      ASSERT_EQ(recorded.problems().attention.size(), 1u);
      EXPECT_EQ(recorded.problems().attention.begin()->first, shape);
    }
}

INSTANTIATE_TEST_SUITE_P(Grids, WindowAttentionTest,
                         ::testing::Values(Case{9, 12, 16, 2, 7, 0},    // padded to 14x14, W-MSA
                                           Case{9, 12, 16, 2, 7, 3},    // SW-MSA with mask and padding
                                           Case{4, 5, 8, 1, 7, 3},      // grid smaller than a window
                                           Case{14, 7, 32, 1, 7, 3},    // exact windows, head dim 32
                                           Case{11, 10, 24, 3, 3, 1})); // other window size

TEST_F(VkTest, WindowAttentionRejectsBadShapes) {
  Graph g(ctx(), "bad");
  Tensor qkv = g.input("qkv", {DType::F32, {4, 4, 30}});
  Tensor b = g.input("b", {DType::F32, {30}});
  Tensor t = g.input("t", {DType::F32, {169, 2}});
  EXPECT_THROW(g.add1(std::make_unique<WindowAttention>(WindowAttentionParams{2, 7, 3}), {qkv, b, t}), Error);
}

}  // namespace
}  // namespace vkpose::test
