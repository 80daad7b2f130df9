// MatMul and Conv2d (shaders/gemm.comp) against the double-precision references, on shapes that
// are not multiples of the tile, unaligned channel counts and degenerate sizes.
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "engine/device.h"
#include "core/error.h"
#include "engine/graph.h"
#include "engine/ops/ops.h"
#include "engine/ops/read_path.h"
#include "engine/tuning.h"
#include "tests/device_variants.h"
#include "tests/reference_ops.h"
#include "tests/vk_test.h"

namespace vkpose::test {
namespace {

// fp32 accumulation error is bounded by a small multiple of eps * sum |a b|.
std::vector<double> gemm_tolerance(const std::vector<double>& abs_sum) {
  std::vector<double> tol(abs_sum.size());
  for (size_t i = 0; i < tol.size(); ++i) tol[i] = 4e-6 * abs_sum[i] + 1e-6;
  return tol;
}

void expect_within(const std::vector<float>& got, const std::vector<double>& want, const std::vector<double>& tol,
                   const std::string& what) {
  ASSERT_EQ(got.size(), want.size());
  size_t bad = 0, worst = 0;
  double worst_ratio = 0;
  for (size_t i = 0; i < got.size(); ++i) {
    double r = std::abs(got[i] - want[i]) / tol[i];
    if (!(r <= 1.0)) {
      ++bad;
      if (!(r <= worst_ratio)) worst_ratio = r, worst = i;
    }
  }
  EXPECT_EQ(bad, 0u) << what << ": worst element " << worst << " got " << got[worst] << " want " << want[worst];
}

double apply(Activation act, double v) {
  switch (act) {
    case Activation::Relu: return ref_relu(v);
    case Activation::LeakyRelu: return ref_leaky_relu(v, 0.2);
    case Activation::Gelu: return ref_gelu(v);
    default: return v;
  }
}

struct GemmCase {
  int64_t M, N, K;
  bool bias;
  Activation act;
  bool residual = false;
};
void PrintTo(const GemmCase& c, std::ostream* os) {
  *os << c.M << "x" << c.N << "x" << c.K << (c.bias ? " bias " : " ") << activation_name(c.act)
      << (c.residual ? " residual" : "");
}

class MatMulTest : public VkTest, public ::testing::WithParamInterface<GemmCase> {};

TEST_P(MatMulTest, MatchesReference) {
  const GemmCase c = GetParam();
  auto a = random_floats(size_t(c.M * c.K), 1), b = random_floats(size_t(c.K * c.N), 2), bias = random_floats(size_t(c.N), 3);
  Graph g(ctx(), "matmul");
  Tensor ta = g.input("a", {DType::F32, {c.M, c.K}});
  Tensor tb = g.input("b", {DType::F32, {c.K, c.N}});
  Tensor tbias = c.bias ? g.constant("bias", {c.N}, bias) : Tensor{};
  auto res = random_floats(size_t(c.M * c.N), 4);
  Tensor tres = c.residual ? g.constant("residual", {c.M, c.N}, res) : Tensor{};
  g.output("c", ops::matmul(g, ta, tb, tbias, {c.act, 0.2f}, "", tres));
  auto prog = g.compile();
  prog->write_input("a", a);
  prog->write_input("b", b);
  prog->run();
  std::vector<double> abs_sum;
  auto want = ref_matmul(a, b, c.bias ? &bias : nullptr, c.M, c.N, c.K, &abs_sum);
  for (size_t i = 0; i < want.size(); ++i) {
    want[i] = apply(c.act, want[i]);
    if (c.residual) want[i] += res[i], abs_sum[i] += std::abs(res[i]);
  }
  expect_within(prog->output_f32("c"), want, gemm_tolerance(abs_sum), "matmul");
}

INSTANTIATE_TEST_SUITE_P(
    Shapes, MatMulTest,
    ::testing::Values(GemmCase{97, 61, 131, false, Activation::None},   // nothing aligned, not tile multiples
                      GemmCase{97, 61, 131, true, Activation::Relu},
                      GemmCase{1, 1, 1, false, Activation::None},       // degenerate
                      GemmCase{5, 7, 1, true, Activation::LeakyRelu},   // K = 1
                      GemmCase{1, 300, 64, true, Activation::Gelu},     // one row
                      GemmCase{300, 1, 64, false, Activation::None},    // one column
                      GemmCase{129, 132, 96, true, Activation::Gelu},   // aligned K and N, ragged tiles
                      GemmCase{256, 256, 260, false, Activation::None}, // exact tiles, K not a multiple of 8
                      GemmCase{130, 20, 48, true, Activation::LeakyRelu},
                      GemmCase{97, 61, 131, true, Activation::Gelu, true},  // fused residual, ragged
                      GemmCase{70, 96, 384, true, Activation::None, true},  // fused residual, aligned
                      GemmCase{1000, 8, 10, true, Activation::Relu},     // narrow tiles: RandLA-like N, K
                      GemmCase{517, 16, 16, true, Activation::LeakyRelu},
                      GemmCase{300, 64, 32, false, Activation::None, true},
                      GemmCase{70, 33, 20, true, Activation::Gelu}));

// Runs `body` with VKPOSE_GEMM_TILE set to `tile`, restoring the previous value.
template <class F>
void with_tile(const char* tile, F body) {
  const char* env = std::getenv("VKPOSE_GEMM_TILE");
  const std::string saved = env ? env : "";
  setenv("VKPOSE_GEMM_TILE", tile, 1);
  body();
  env ? setenv("VKPOSE_GEMM_TILE", saved.c_str(), 1) : unsetenv("VKPOSE_GEMM_TILE");
}

// Every tile the per-problem choice can make (and odd ones) computes the same GEMM and conv.
TEST_F(VkTest, GemmAnyTileMatchesReference) {
  const int64_t M = 97, N = 61, K = 131;
  auto a = random_floats(size_t(M * K), 5), b = random_floats(size_t(K * N), 6), bias = random_floats(size_t(N), 7);
  auto x = random_floats(size_t(13 * 17 * 8), 8), w = random_floats(size_t(9 * 8 * 12), 9);
  std::vector<double> mm_sum, conv_sum;
  const auto mm_want = ref_matmul(a, b, &bias, M, N, K, &mm_sum);
  int64_t oh, ow;
  const auto conv_want = ref_conv2d(x, w, nullptr, 13, 17, 8, 3, 3, 12, 1, 1, 1, &oh, &ow, &conv_sum);
  for (const char* tile : {"32x2x1x64x1", "16x2x1x64x1", "8x2x1x64x1", "32x4x8x64x1", "16x4x8x64x1", "8x4x8x64x1",
                           "16x4x8x64x2", "8x4x8x64x2", "32x3x8x64x1", "16x3x8x64x2", "8x2x16x128x1", "16x2x16x16x2", "3x3x5x40x3"}) {
    with_tile(tile, [&] {
      Graph g(ctx(), "matmul");
      Tensor ta = g.input("a", {DType::F32, {M, K}});
      g.output("c", ops::matmul(g, ta, g.constant("b", {K, N}, b), g.constant("bias", {N}, bias)));
      Tensor tx = g.input("x", {DType::F32, {13, 17, 8}});
      g.output("y", ops::conv2d(g, tx, g.constant("w", {3, 3, 8, 12}, w), {}, ConvParams::same(1, 1)));
      auto prog = g.compile();
      prog->write_input("a", a);
      prog->write_input("x", x);
      prog->run();
      expect_within(prog->output_f32("c"), mm_want, gemm_tolerance(mm_sum), std::string("matmul, tile ") + tile);
      expect_within(prog->output_f32("y"), conv_want, gemm_tolerance(conv_sum), std::string("conv, tile ") + tile);
    });
  }
}

TEST_F(VkTest, GemmTileOverrideIsValidated) {
  with_tile("16x4x3x64x2", [&] {  // LOCAL not a multiple of XC
    EXPECT_THROW(GemmTiling::for_problem(ctx().caps(), {64, 64, 64}), Error);
  });
}

// Every tile and read path the tuner can choose (gemm_tile_candidates, read_path_candidates),
// set as the per-shape choice of shapes wide and tall enough that no candidate is left out, on a
// dense GEMM and an implicit 3x3 convolution with ragged tiles. The shapes are the ones the
// kernel looks its choice up by: collected from the graph (engine/tuning.h).
TEST_F(VkTest, GemmEveryTuningCandidateMatchesReference) {
  if (std::getenv("VKPOSE_GEMM_TILE")) GTEST_SKIP() << "VKPOSE_GEMM_TILE forces the tile";
  const int64_t M = 1100, N = 70, K = 37, H = 35, W = 33, Cin = 8, Cout = 68;
  auto a = random_floats(size_t(M * K), 11), b = random_floats(size_t(K * N), 12), bias = random_floats(size_t(N), 13);
  auto x = random_floats(size_t(H * W * Cin), 14), w = random_floats(size_t(9 * Cin * Cout), 15);
  std::vector<double> mm_sum, conv_sum;
  const auto mm_want = ref_matmul(a, b, &bias, M, N, K, &mm_sum);
  int64_t oh, ow;
  const auto conv_want = ref_conv2d(x, w, nullptr, H, W, Cin, 3, 3, Cout, 1, 1, 1, &oh, &ow, &conv_sum);
  auto run = [&](const std::string& what) {
    Graph g(ctx(), "candidates");
    Tensor ta = g.input("a", {DType::F32, {M, K}});
    g.output("c", ops::matmul(g, ta, g.constant("b", {K, N}, b), g.constant("bias", {N}, bias)));
    Tensor tx = g.input("x", {DType::F32, {H, W, Cin}});
    g.output("y", ops::conv2d(g, tx, g.constant("w", {3, 3, Cin, Cout}, w), {}, ConvParams::same(1, 1)));
    auto prog = g.compile();
    prog->write_input("a", a);
    prog->write_input("x", x);
    prog->run();
    expect_within(prog->output_f32("c"), mm_want, gemm_tolerance(mm_sum), "matmul, " + what);
    expect_within(prog->output_f32("y"), conv_want, gemm_tolerance(conv_sum), "conv, " + what);
  };
  std::vector<GemmShape> shapes;
  {
    ProblemCollection collection(ctx());
    run("the rules");
    for (const auto& [shape, k] : collection.problems().gemm) shapes.push_back(shape);
  }
  ASSERT_EQ(shapes, (std::vector<GemmShape>{{M, N, K, 1, 1}, {H * W, Cout, 9 * Cin, 9, 1}}));
  // The candidates of every device class's rule (lavapipe's two, GPUs'), whichever this device is.
  for (GemmTileRule rule : {GemmTileRule::Cpu, GemmTileRule::CpuFetchCalls, GemmTileRule::Gpu}) {
    ScopedCaps device_class(ctx(), [&](DeviceCaps& c) { c.preferences.gemm_tile_rule = rule; });
    for (const GemmShape& s : shapes) {
      const std::vector<GemmTiling> tiles = gemm_tile_candidates(ctx().caps(), s);
      ASSERT_GE(tiles.size(), 8u) << "a candidate tile was left out for " << s.M << "x" << s.N;
      for (const GemmTiling& t : tiles)
        for (ReadPath r : read_path_candidates(ctx().caps())) {
          ScopedCaps caps(ctx(), [&](DeviceCaps& c) { c.preferences.gemm_tiles[s] = t, c.preferences.gemm_read_paths[s] = r; });
          run("rule " + std::to_string(int(rule)) + ", shape " + std::to_string(s.M) + "x" + std::to_string(s.N) +
              " tile " + t.str() + (r == ReadPath::Texel ? " texel" : " storage"));
        }
    }
  }
}

// Row broadcast within subgroups (shaders/gemm.comp, BROADCAST_LANES) with every tile of these
// that broadcasts on this device's subgroup size under the CpuFetchCalls rule: rows past M, lanes
// past N, ragged K and channels, padded taps, a batched GEMM (Winograd), a residual; on both read
// paths; and the same tiles in the `nosubgroup` module (no broadcast) on a device without
// subgroups.
TEST_F(VkTest, GemmRowBroadcastMatchesReference) {
  if (std::getenv("VKPOSE_GEMM_TILE")) GTEST_SKIP() << "VKPOSE_GEMM_TILE forces the tile";
  const int64_t M = 97, N = 189, K = 131, H = 13, W = 17, Cin = 6, Cout = 140;
  auto a = random_floats(size_t(M * K), 31), b = random_floats(size_t(K * N), 32), bias = random_floats(size_t(N), 33);
  auto r = random_floats(size_t(M * N), 34);
  auto x = random_floats(size_t(H * W * Cin), 35), w = random_floats(size_t(9 * Cin * Cout), 36);
  auto x8 = random_floats(size_t(H * W * 8), 37), w8 = random_floats(size_t(9 * 8 * Cout), 38);
  std::vector<double> mm_sum, conv_sum, conv8_sum;
  auto mm_want = ref_matmul(a, b, &bias, M, N, K, &mm_sum);
  for (size_t i = 0; i < mm_want.size(); ++i) mm_want[i] += r[i];
  int64_t oh, ow;
  const auto conv_want = ref_conv2d(x, w, nullptr, H, W, Cin, 3, 3, Cout, 1, 1, 1, &oh, &ow, &conv_sum);
  const auto conv8_want = ref_conv2d(x8, w8, nullptr, H, W, 8, 3, 3, Cout, 1, 1, 1, &oh, &ow, &conv8_sum);
  auto run = [&](const std::string& what) {
    Graph g(ctx(), "broadcast");
    Tensor ta = g.input("a", {DType::F32, {M, K}}), tr = g.input("r", {DType::F32, {M, N}});
    g.output("c", ops::matmul(g, ta, g.constant("b", {K, N}, b), g.constant("bias", {N}, bias), {}, "", tr));
    Tensor tx = g.input("x", {DType::F32, {H, W, Cin}}), tx8 = g.input("x8", {DType::F32, {H, W, 8}});
    g.output("y", ops::conv2d(g, tx, g.constant("w", {3, 3, Cin, Cout}, w), {}, ConvParams::same(1, 1)));
    g.output("z", ops::conv3x3_winograd(g, tx8, w8, {}, {}, "winograd"));
    auto prog = g.compile();
    prog->write_input("a", a);
    prog->write_input("r", r);
    prog->write_input("x", x);
    prog->write_input("x8", x8);
    prog->run();
    expect_within(prog->output_f32("c"), mm_want, gemm_tolerance(mm_sum), "matmul, " + what);
    expect_within(prog->output_f32("y"), conv_want, gemm_tolerance(conv_sum), "conv, " + what);
    std::vector<double> winograd_tol(conv8_sum.size());  // Winograd's transforms: 5x the direct bound
    for (size_t i = 0; i < winograd_tol.size(); ++i) winograd_tol[i] = 2e-5 * conv8_sum[i] + 1e-6;
    expect_within(prog->output_f32("z"), conv8_want, winograd_tol, "winograd, " + what);
  };
  ScopedCaps fetch_calls(ctx(), [](DeviceCaps& c) { c.preferences.gemm_tile_rule = GemmTileRule::CpuFetchCalls; });
  int broadcasting = 0;
  for (const char* tile : {"16x2x16x16x2", "32x1x16x32x1", "8x2x8x16x1", "4x3x4x8x2", "16x4x8x64x2"}) {
    GemmTiling t;
    ASSERT_EQ(std::sscanf(tile, "%dx%dx%dx%dx%d", &t.tm, &t.tn4, &t.xc, &t.local, &t.unroll), 5);
    if (gemm_broadcast_lanes(ctx().caps(), t) == 0) continue;
    ++broadcasting;
    with_tile(tile, [&] {
      for (const DeviceVariant& v : {DeviceVariant{"texel reads", [](DeviceCaps&) {}}, storage_reads(), no_subgroups()}) {
        ScopedCaps caps(ctx(), v.narrow);
        EXPECT_EQ(gemm_broadcast_lanes(ctx().caps(), t) > 0, v.name != "no_subgroups");
        run(std::string("tile ") + tile + ", " + v.name);
      }
    });
  }
  EXPECT_GE(broadcasting, 2) << "subgroup size " << ctx().caps().subgroup_size;
}

// A tile is at most about twice as wide as a narrow problem, whatever the device.
TEST_F(VkTest, GemmNarrowProblemsGetNarrowTiles) {
  if (std::getenv("VKPOSE_GEMM_TILE")) GTEST_SKIP() << "VKPOSE_GEMM_TILE forces the tile";
  for (int64_t n : {4, 8, 10, 16, 32, 64}) {
    const GemmTiling t = GemmTiling::for_problem(ctx().caps(), {307200, n, 16});
    EXPECT_LE(t.cols(), std::max<int64_t>(8, 2 * n)) << "N=" << n << ": " << t.str();
  }
}

// A small problem is spread over several workgroups (so over every lavapipe thread or GPU core).
TEST_F(VkTest, GemmSmallProblemsGetSeveralWorkgroups) {
  if (std::getenv("VKPOSE_GEMM_TILE")) GTEST_SKIP() << "VKPOSE_GEMM_TILE forces the tile";
  for (GemmShape s : {GemmShape{1200, 16, 16}, GemmShape{1024, 64, 72}, GemmShape{4800, 128, 32, 9}}) {
    const GemmTiling t = GemmTiling::for_problem(ctx().caps(), s);
    const int64_t wgs = (s.M + t.rows() - 1) / t.rows() * ((s.N + t.cols() - 1) / t.cols());
    EXPECT_GE(wgs, 2) << s.M << "x" << s.N << ": " << t.str();
  }
}

// On lavapipe a GEMM's workgroups cover 96 or 128 columns, whichever leaves fewer lanes idle;
// where rows are broadcast (lavapipe from Mesa 25), every wide GEMM takes the broadcasting tile.
TEST_F(VkTest, GemmCpuTileFitsTheColumns) {
  if (std::getenv("VKPOSE_GEMM_TILE")) GTEST_SKIP() << "VKPOSE_GEMM_TILE forces the tile";
  if (ctx().caps().preferences.gemm_tile_rule == GemmTileRule::Gpu) GTEST_SKIP() << "the column rule is lavapipe's";
  const bool broadcast = gemm_broadcast_lanes(ctx().caps(), GemmTiling::for_problem(ctx().caps(), {19200, 384, 384})) > 0;
  for (auto [n, want_cols] : {std::pair{96, 96}, {288, 96}, {192, 96}, {128, 128}, {256, 128}, {384, 128}, {768, 128}}) {
    const GemmTiling t = GemmTiling::for_problem(ctx().caps(), {19200, n, 384});
    EXPECT_EQ(t.cols(), broadcast ? 128 : want_cols) << n << " columns: " << t.str();
    EXPECT_EQ(gemm_broadcast_lanes(ctx().caps(), t) > 0, broadcast) << n << " columns: " << t.str();
  }
}

TEST_F(VkTest, MatMulFlattensLeadingDimensions) {
  auto a = random_floats(3 * 5 * 8, 4), b = random_floats(8 * 12, 5);
  Graph g(ctx(), "matmul3d");
  Tensor ta = g.input("a", {DType::F32, {3, 5, 8}});
  Tensor out = ops::matmul(g, ta, g.constant("b", {8, 12}, b));
  EXPECT_EQ(g.desc(out).shape, (Shape{3, 5, 12}));
  g.output("c", out);
  auto prog = g.compile();
  prog->write_input("a", a);
  prog->run();
  std::vector<double> abs_sum;
  auto want = ref_matmul(a, b, nullptr, 15, 12, 8, &abs_sum);
  expect_within(prog->output_f32("c"), want, gemm_tolerance(abs_sum), "matmul rank 3");
}

TEST_F(VkTest, MatMulShapeMismatchNamesOpAndShapes) {
  Graph g(ctx(), "bad");
  Tensor a = g.input("a", {DType::F32, {97, 131}});
  Tensor b = g.input("b", {DType::F32, {130, 61}});
  try {
    ops::matmul(g, a, b);
    FAIL() << "no error";
  } catch (const Error& e) {
    std::string m = e.what();
    EXPECT_NE(m.find("matmul"), std::string::npos) << m;
    EXPECT_NE(m.find("f32[97,131]"), std::string::npos) << m;
    EXPECT_NE(m.find("f32[130,61]"), std::string::npos) << m;
  }
}

struct ConvCase {
  int64_t H, W, Cin, Cout, KH, KW;
  int stride, pad;
  bool bias;
  Activation act;
  int pad_end = -1;  // -1: same as pad
};
void PrintTo(const ConvCase& c, std::ostream* os) {
  *os << c.H << "x" << c.W << "x" << c.Cin << "->" << c.Cout << " k" << c.KH << "x" << c.KW << " s" << c.stride
      << " p" << c.pad << "/" << c.pad_end << (c.bias ? " bias " : " ") << activation_name(c.act);
}

class Conv2dTest : public VkTest, public ::testing::WithParamInterface<ConvCase> {};

TEST_P(Conv2dTest, MatchesReference) {
  const ConvCase c = GetParam();
  auto x = random_floats(size_t(c.H * c.W * c.Cin), 11);
  auto w = random_floats(size_t(c.KH * c.KW * c.Cin * c.Cout), 12);
  auto bias = random_floats(size_t(c.Cout), 13);
  Graph g(ctx(), "conv");
  Tensor tx = g.input("x", {DType::F32, {c.H, c.W, c.Cin}});
  Tensor tw = g.constant("w", {c.KH, c.KW, c.Cin, c.Cout}, w);
  Tensor tb = c.bias ? g.constant("bias", {c.Cout}, bias) : Tensor{};
  const int pad_end = c.pad_end < 0 ? c.pad : c.pad_end;
  g.output("y", ops::conv2d(g, tx, tw, tb, {c.stride, c.pad, pad_end}, {c.act, 0.2f}));
  auto prog = g.compile();
  prog->write_input("x", x);
  prog->run();
  int64_t oh, ow;
  std::vector<double> abs_sum;
  auto want = ref_conv2d(x, w, c.bias ? &bias : nullptr, c.H, c.W, c.Cin, c.KH, c.KW, c.Cout, c.stride, c.pad, pad_end,
                         &oh, &ow, &abs_sum);
  for (double& v : want) v = apply(c.act, v);
  EXPECT_EQ(prog->output_desc("y").shape, (Shape{oh, ow, c.Cout}));
  expect_within(prog->output_f32("y"), want, gemm_tolerance(abs_sum), "conv2d");
}

INSTANTIATE_TEST_SUITE_P(
    Shapes, Conv2dTest,
    ::testing::Values(ConvCase{13, 17, 8, 12, 3, 3, 1, 1, true, Activation::Relu},   // 3x3 pad 1, aligned channels
                      ConvCase{13, 17, 3, 5, 3, 3, 1, 1, true, Activation::None},    // unaligned channels
                      ConvCase{7, 9, 96, 20, 1, 1, 1, 0, true, Activation::Relu},    // 1x1
                      ConvCase{18, 22, 3, 8, 4, 4, 4, 0, true, Activation::None},    // patch embedding 4x4/4, ragged
                      ConvCase{1, 1, 1, 1, 1, 1, 1, 0, false, Activation::None},     // degenerate
                      ConvCase{1, 1, 4, 6, 3, 3, 1, 1, true, Activation::Relu},      // 3x3 over one pixel
                      ConvCase{11, 6, 16, 36, 3, 3, 2, 1, false, Activation::None},  // stride 2
                      ConvCase{5, 131, 12, 9, 3, 3, 1, 1, true, Activation::Relu},   // wide, odd Cout
                      ConvCase{19, 21, 3, 8, 4, 4, 4, 0, true, Activation::None, 3},  // patch embed, corner pad
                      // Patch convolutions read as kh x 1 over kw * cin channels (engine/ops/gemm.cpp):
                      ConvCase{21, 24, 3, 10, 4, 4, 4, 0, true, Activation::None, 3},  // ragged rows
                      ConvCase{9, 10, 2, 7, 2, 2, 2, 0, true, Activation::Relu},       // 2x2/2
                      ConvCase{12, 16, 1, 5, 4, 4, 4, 0, false, Activation::None},     // one channel
                      ConvCase{8, 12, 3, 6, 2, 4, 4, 0, true, Activation::None}));     // 2x4/4

TEST_F(VkTest, Conv2dChannelMismatchIsAnError) {
  Graph g(ctx(), "bad");
  Tensor x = g.input("x", {DType::F32, {8, 8, 16}});
  Tensor w = g.input("w", {DType::F32, {3, 3, 8, 4}});
  EXPECT_THROW(ops::conv2d(g, x, w, {}, ConvParams::same(1, 1)), Error);
}

}  // namespace
}  // namespace vkpose::test

#include "engine/ops/winograd.h"

namespace vkpose::test {
namespace {

struct WinogradCase {
  int64_t H, W, Cin, Cout;
  bool bias;
  Activation act;
  bool residual;
};
void PrintTo(const WinogradCase& c, std::ostream* os) {
  *os << c.H << "x" << c.W << "x" << c.Cin << "->" << c.Cout << (c.bias ? " bias " : " ") << activation_name(c.act)
      << (c.residual ? " residual" : "");
}

class WinogradTest : public VkTest, public ::testing::WithParamInterface<WinogradCase> {};

// Winograd F(4x4, 3x3) against the direct definition; its transforms add rounding of about
// 1e-6 relative to sum |x w|, hence the looser bound than the direct kernel's. Each choice the
// tuner can make for the shape (conv3x3_winograd_candidates: Winograd, or the direct kernel in
// its place) as the shape's tuned choice; the schedule shows which op the graph got.
TEST_P(WinogradTest, MatchesDirectConvolution) {
  const WinogradCase c = GetParam();
  auto x = random_floats(size_t(c.H * c.W * c.Cin), 101);
  auto w = random_floats(size_t(9 * c.Cin * c.Cout), 102);
  auto bias = random_floats(size_t(c.Cout), 103);
  auto res = random_floats(size_t(c.H * c.W * c.Cout), 104);
  int64_t oh, ow;
  std::vector<double> abs_sum;
  auto want = ref_conv2d(x, w, c.bias ? &bias : nullptr, c.H, c.W, c.Cin, 3, 3, c.Cout, 1, 1, 1, &oh, &ow, &abs_sum);
  std::vector<double> tol(want.size());
  for (size_t i = 0; i < want.size(); ++i) {
    want[i] = apply(c.act, want[i]) + (c.residual ? res[i] : 0.0);
    tol[i] = 2e-5 * abs_sum[i] + 1e-5;
  }
  for (bool winograd : conv3x3_winograd_candidates()) {
    const Conv3x3Shape shape{c.H, c.W, c.Cin, c.Cout};
    ScopedCaps caps(ctx(), [&](DeviceCaps& d) { d.preferences.conv3x3_winograd[shape] = winograd; });
    Graph g(ctx(), "winograd");
    Tensor tx = g.input("x", {DType::F32, {c.H, c.W, c.Cin}});
    Tensor tb = c.bias ? g.constant("bias", {c.Cout}, bias) : Tensor{};
    Tensor tr = c.residual ? g.constant("res", {c.H, c.W, c.Cout}, res) : Tensor{};
    g.output("y", ops::conv3x3_winograd(g, tx, w, tb, {c.act, 0.2f}, "conv", tr));
    auto prog = g.compile();
    bool has_winograd = false;
    for (const std::string& label : prog->schedule()) has_winograd |= label.find("winograd") != std::string::npos;
    EXPECT_EQ(has_winograd, winograd);
    prog->write_input("x", x);
    prog->run();
    expect_within(prog->output_f32("y"), want, tol, winograd ? "winograd" : "direct in its place");
  }
}

INSTANTIATE_TEST_SUITE_P(Shapes, WinogradTest,
                         ::testing::Values(WinogradCase{13, 17, 8, 12, true, Activation::Relu, false},  // ragged tiles
                                           WinogradCase{4, 4, 4, 4, false, Activation::None, false},    // one tile
                                           WinogradCase{1, 1, 4, 8, true, Activation::Relu, false},     // one pixel
                                           WinogradCase{30, 22, 16, 20, true, Activation::None, true},  // residual
                                           WinogradCase{9, 40, 64, 36, true, Activation::Relu, false}));

TEST_F(VkTest, WinogradBandsCoverTallImages) {
  // 4 x 4 x 1024 x 1024 transformed tiles per tile row: a 150-row image needs several bands.
  const int64_t H = 150, W = 8, C = 1024, K = 4;
  auto x = random_floats(size_t(H * W * C), 105);
  auto w = random_floats(size_t(9 * C * K), 106);
  Graph g(ctx(), "winograd bands");
  Tensor tx = g.input("x", {DType::F32, {H, W, C}});
  std::vector<float> wide(size_t(9 * C * C), 0.f);  // Cout = C so the workspace is C wide too
  for (int64_t i = 0; i < 9 * C; ++i)
    for (int64_t k = 0; k < K; ++k) wide[size_t(i * C + k)] = w[size_t(i * K + k)];
  g.output("y", ops::conv3x3_winograd(g, tx, wide, {}, {}, "conv"));
  auto prog = g.compile();
  prog->write_input("x", x);
  prog->run();
  auto y = prog->output_f32("y");
  int64_t oh, ow;
  std::vector<double> abs_sum;
  auto want = ref_conv2d(x, w, nullptr, H, W, C, 3, 3, K, 1, 1, 1, &oh, &ow, &abs_sum);
  std::vector<float> got;
  for (int64_t p = 0; p < H * W; ++p)
    for (int64_t k = 0; k < K; ++k) got.push_back(y[size_t(p * C + k)]);
  std::vector<double> tol(want.size());
  for (size_t i = 0; i < tol.size(); ++i) tol[i] = 2e-5 * abs_sum[i] + 1e-5;
  expect_within(got, want, tol, "winograd bands");
}

}  // namespace
}  // namespace vkpose::test

namespace vkpose::test {
namespace {

// matmul_columns reads a column window of a wider A in place (aligned and unaligned windows).
TEST_F(VkTest, MatMulOnAColumnWindow) {
  struct Case { int64_t M, W, offset, K, N; } cases[] = {{97, 140, 5, 61, 33}, {50, 384, 128, 128, 128}, {3, 8, 0, 8, 4}};
  for (const Case& c : cases) {
    auto a = random_floats(size_t(c.M * c.W), 111), b = random_floats(size_t(c.K * c.N), 112);
    auto bias = random_floats(size_t(c.N), 113);
    Graph g(ctx(), "columns");
    Tensor ta = g.input("a", {DType::F32, {c.M, c.W}});
    g.output("c", ops::matmul_columns(g, ta, c.offset, g.constant("b", {c.K, c.N}, b), g.constant("bias", {c.N}, bias),
                                      {Activation::Relu}));
    auto prog = g.compile();
    prog->write_input("a", a);
    prog->run();
    std::vector<float> window;
    for (int64_t m = 0; m < c.M; ++m)
      for (int64_t k = 0; k < c.K; ++k) window.push_back(a[size_t(m * c.W + c.offset + k)]);
    std::vector<double> abs_sum;
    auto want = ref_matmul(window, b, &bias, c.M, c.N, c.K, &abs_sum);
    for (double& v : want) v = ref_relu(v);
    expect_within(prog->output_f32("c"), want, gemm_tolerance(abs_sum), "matmul_columns");
  }
  Graph g(ctx(), "bad window");
  Tensor ta = g.input("a", {DType::F32, {4, 10}});
  EXPECT_THROW(ops::matmul_columns(g, ta, 4, g.input("b", {DType::F32, {8, 2}})), Error);
}

}  // namespace
}  // namespace vkpose::test
