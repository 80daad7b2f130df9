// Bilinear resize / sampling, adaptive average pooling and the PatchMerging gather against plain
// C++ references of PyTorch's definitions, on odd sizes and unaligned channel counts.
#include <cmath>
#include <random>

#include "core/error.h"
#include "engine/graph.h"
#include "engine/ops/resample.h"
#include "tests/device_variants.h"
#include "tests/reference_ops.h"
#include "tests/vk_test.h"

namespace vkpose::test {
namespace {

struct Size {
  int h, w, c, oh, ow;
};
void PrintTo(const Size& s, std::ostream* os) { *os << s.h << "x" << s.w << "x" << s.c << "->" << s.oh << "x" << s.ow; }

class ResizeTest : public VkTest, public ::testing::WithParamInterface<Size> {};

void expect_resize_matches(Context& ctx, const Size& s, const std::string& what) {
  auto x = random_floats(size_t(s.h) * s.w * s.c, 91);
  auto add = random_floats(size_t(s.oh) * s.ow * s.c, 92);
  const bool with_addend = s.c % 4 == 0;
  Graph g(ctx, "resize");
  Tensor tx = g.input("x", {DType::F32, {s.h, s.w, s.c}});
  Tensor ta = with_addend ? g.constant("a", {s.oh, s.ow, s.c}, add) : Tensor{};
  g.output("y", ops::resize_bilinear(g, tx, s.oh, s.ow, ta));
  auto prog = g.compile();
  prog->write_input("x", x);
  prog->run();
  auto want = ref_resize(x, s.h, s.w, s.c, s.oh, s.ow);
  if (with_addend)
    for (size_t i = 0; i < want.size(); ++i) want[i] += add[i];
  expect_near_all(prog->output_f32("y"), want, 1e-6, 1e-6, what);
}

TEST_P(ResizeTest, MatchesPyTorchDefinition) { expect_resize_matches(ctx(), GetParam(), "resize"); }

// The storage-buffer read path and folded grids (tests/device_variants.h), aligned and not.
TEST_F(VkTest, ResizeOnEveryReadPathAndGrid) {
  for (const DeviceVariant& v : {storage_reads(), folded_grids()}) {
    ScopedCaps caps(ctx(), v.narrow);
    for (const Size& s : {Size{7, 9, 5, 15, 20}, Size{15, 20, 8, 30, 40}}) expect_resize_matches(ctx(), s, "resize " + v.name);
  }
}

INSTANTIATE_TEST_SUITE_P(Sizes, ResizeTest,
                         ::testing::Values(Size{7, 9, 5, 15, 20}, Size{15, 20, 8, 30, 40}, Size{1, 1, 4, 3, 3},
                                           Size{20, 15, 3, 7, 4}, Size{6, 6, 12, 15, 20}));

TEST_F(VkTest, SampleAtPixelsEqualsTheFullResizeAtThosePixels) {
  const int h = 30, w = 40, c = 12, oh = 120, ow = 160;
  auto x = random_floats(size_t(h) * w * c, 93);
  std::vector<int32_t> pixels = {0, ow - 1, (oh - 1) * ow, oh * ow - 1, 5 * ow + 3};
  std::mt19937 rng(94);
  while (pixels.size() < 97) pixels.push_back(int32_t(rng() % (oh * ow)));
  Graph g(ctx(), "sample");
  Tensor tx = g.input("x", {DType::F32, {h, w, c}});
  Tensor tp = g.input("pixels", {DType::I32, {int64_t(pixels.size())}});
  g.output("y", ops::sample_at_pixels(g, tx, tp, oh, ow));
  auto prog = g.compile();
  prog->write_input("x", x);
  prog->write_input("pixels", pixels);
  prog->run();
  auto full = ref_resize(x, h, w, c, oh, ow);
  std::vector<double> want;
  for (int32_t p : pixels)
    for (int k = 0; k < c; ++k) want.push_back(full[size_t(p) * c + k]);
  expect_near_all(prog->output_f32("y"), want, 1e-6, 1e-6, "sample_at_pixels");
}

TEST_F(VkTest, AdaptiveAvgPoolMatchesPyTorchBins) {
  for (auto [h, w, c, s] : {std::tuple{15, 20, 6, 1}, std::tuple{15, 20, 6, 2}, std::tuple{15, 20, 6, 3},
                            std::tuple{15, 20, 6, 6}, std::tuple{4, 5, 3, 6}}) {  // last: output larger than input
    auto x = random_floats(size_t(h) * w * c, 95);
    Graph g(ctx(), "pool");
    Tensor tx = g.input("x", {DType::F32, {h, w, c}});
    g.output("y", ops::adaptive_avg_pool(g, tx, s, s));
    auto prog = g.compile();
    prog->write_input("x", x);
    prog->run();
    expect_near_all(prog->output_f32("y"), ref_adaptive_avg_pool(x, h, w, c, s, s), 1e-6, 1e-6,
                    "adaptive_avg_pool " + std::to_string(s));
  }
}

TEST_F(VkTest, PatchMergeUsesMmsegChannelOrderAndZeroPads) {
  for (auto [h, w, c] : {std::tuple{5, 7, 6}, std::tuple{4, 4, 4}, std::tuple{1, 1, 1}}) {
    auto x = random_floats(size_t(h) * w * c, 96);
    Graph g(ctx(), "merge");
    Tensor tx = g.input("x", {DType::F32, {h, w, c}});
    Tensor y = ops::patch_merge(g, tx);
    const int oh = (h + 1) / 2, ow = (w + 1) / 2;
    ASSERT_EQ(g.desc(y).shape, (Shape{oh, ow, 4 * c}));
    g.output("y", y);
    auto prog = g.compile();
    prog->write_input("x", x);
    prog->run();
    expect_near_all(prog->output_f32("y"), ref_patch_merge(x, h, w, c), 0, 0, "patch_merge");
  }
}

TEST_F(VkTest, ResampleOpsRejectBadShapes) {
  Graph g(ctx(), "bad");
  Tensor flat = g.input("flat", {DType::F32, {10, 3}});
  Tensor img = g.input("img", {DType::F32, {4, 4, 3}});
  Tensor fpix = g.input("fpix", {DType::F32, {5}});
  EXPECT_THROW(ops::resize_bilinear(g, flat, 8, 8), Error);
  EXPECT_THROW(ops::sample_at_pixels(g, img, fpix, 16, 16), Error);
  EXPECT_THROW(ops::adaptive_avg_pool(g, img, 0, 5), Error);
}

}  // namespace
}  // namespace vkpose::test
