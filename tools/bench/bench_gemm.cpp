// GEMM and convolution kernels at SwinDePose's real shapes, timed with GPU timestamps. Baselines
// in the same run: Eigen's sgemm (same thread count as lavapipe: 2) on the largest shapes, and
// the kernel with the one fixed per-device tile it used before tiles were chosen per problem
// ("device_tile"); and fp16 storage against fp32 ("<shape>_fp16/vkpose" against its "fp32"
// baseline: image, weights and output stored as fp16, fp32 arithmetic). VKPOSE_GEMM_TILE=TMxTN4xXCxLOCALxUNROLL forces one tile on the "vkpose" runs
// (how the per-problem table in engine/ops/gemm.cpp was measured).
#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <cstdlib>
#include <memory>
#include <random>

#include "engine/device.h"
#include "engine/graph.h"
#include "engine/half.h"
#include "engine/ops/ops.h"
#include "engine/ops/winograd.h"

namespace {

using namespace vkpose;

Context& context() {
  static Context ctx;
  return ctx;
}

std::vector<float> random_floats(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> d(-1.f, 1.f);
  std::vector<float> v(n);
  for (float& x : v) x = d(rng);
  return v;
}

enum class Tile { PerProblem, Device };

// The tile every GEMM got before tiling depended on the problem.
const char* fixed_device_tile() {
  return context().caps().preferences.gemm_tile_rule == GemmTileRule::Gpu ? "8x2x16x128x1" : "16x4x8x64x2";
}

// Compiles `build`'s graph; with Tile::Device, under the old fixed tile (the override is read
// while the graph records its commands).
std::unique_ptr<Program> compile(Graph& g, Tile tile) {
  const char* env = std::getenv("VKPOSE_GEMM_TILE");
  const std::string saved = env ? env : "";
  if (tile == Tile::Device) setenv("VKPOSE_GEMM_TILE", fixed_device_tile(), 1);
  auto prog = g.compile({.profile = true});
  if (tile == Tile::Device) env ? setenv("VKPOSE_GEMM_TILE", saved.c_str(), 1) : unsetenv("VKPOSE_GEMM_TILE");
  return prog;
}

// Runs `prog` once to warm up (pipeline compile), then times each run by its GPU timestamps.
void time_program(benchmark::State& state, Program& prog, double flops, const std::string& label) {
  prog.run();
  for (auto _ : state) {
    prog.run();
    state.SetIterationTime(prog.profile().total_ms() / 1e3);
  }
  state.counters["GFLOP/s"] = benchmark::Counter(flops / 1e9, benchmark::Counter::kIsIterationInvariantRate);
  state.SetLabel(label);
}

std::string tile_label(Tile tile, const GemmShape& s) {
  if (tile == Tile::Device) return fixed_device_tile();
  return GemmTiling::for_problem(context().caps(), s).str();
}

void vk_matmul(benchmark::State& state, Tile tile, int64_t M, int64_t N, int64_t K) {
  Graph g(context(), "bench matmul");
  Tensor a = g.input("a", {DType::F32, {M, K}});
  Tensor bias = g.constant("bias", {N}, random_floats(size_t(N), 3));
  g.output("c", ops::matmul(g, a, g.constant("b", {K, N}, random_floats(size_t(K * N), 2)), bias));
  auto prog = compile(g, tile);
  prog->write_input("a", random_floats(size_t(M * K), 1));
  time_program(state, *prog, 2.0 * M * N * K, tile_label(tile, {M, N, K}));
}

// A k x k convolution (a dense [M, K] x [K, N] GEMM is the 1x1 case over an M x 1 image) with its
// image, weights and output stored as `storage` (F32, or F16: fp32 arithmetic).
void vk_conv(benchmark::State& state, Tile tile, int64_t H, int64_t W, int64_t Cin, int64_t Cout, int k,
             DType storage = DType::F32) {
  Graph g(context(), "bench conv");
  Tensor x = g.input("x", {storage, {H, W, Cin}});
  const std::vector<float> w = random_floats(size_t(k * k * Cin * Cout), 2);
  const std::vector<uint16_t> w16 = to_half(w);
  Tensor tw = storage == DType::F16 ? g.constant("w", {DType::F16, {k, k, Cin, Cout}}, w16.data())
                                    : g.constant("w", {k, k, Cin, Cout}, w);
  Tensor b = g.constant("b", {Cout}, random_floats(size_t(Cout), 3));
  g.set_float_storage(storage);
  g.output("y", ops::conv2d(g, x, tw, b, ConvParams::same(1, k / 2), {Activation::Relu}));
  auto prog = compile(g, tile);
  const std::vector<float> input = random_floats(size_t(H * W * Cin), 1);
  if (storage == DType::F16) prog->write_input("x", to_half(input));
  else prog->write_input("x", input);
  time_program(state, *prog, 2.0 * H * W * Cout * k * k * Cin, tile_label(tile, {H * W, Cout, k * k * Cin, k * k}));
}

// Winograd F(4x4,3x3) 3x3 convolution: transforms + 36 batched GEMMs [H*W/16, Cin] x [Cin, Cout].
// GFLOP/s counts the direct convolution's FLOPs, as the model profile does.
void vk_winograd(benchmark::State& state, Tile tile, int64_t H, int64_t W, int64_t Cin, int64_t Cout) {
  Graph g(context(), "bench winograd");
  Tensor x = g.input("x", {DType::F32, {H, W, Cin}});
  Tensor b = g.constant("b", {Cout}, random_floats(size_t(Cout), 3));
  g.output("y", ops::conv3x3_winograd(g, x, random_floats(size_t(9 * Cin * Cout), 2), b, {Activation::Relu}, "conv"));
  auto prog = compile(g, tile);
  prog->write_input("x", random_floats(size_t(H * W * Cin), 1));
  const GemmShape gemm{(H / 4) * (W / 4), Cout, Cin, 1, 36};
  time_program(state, *prog, 2.0 * H * W * Cout * 9 * Cin, tile_label(tile, gemm));
}

// Eigen baseline: the same GEMM (for a convolution: its im2col matrix, built outside the timed
// loop, which flatters Eigen slightly).
void eigen_gemm(benchmark::State& state, int64_t M, int64_t N, int64_t K) {
  Eigen::setNbThreads(2);
  using Mat = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  Mat a = Mat::Random(M, K), b = Mat::Random(K, N), c(M, N);
  c.noalias() = a * b;
  for (auto _ : state) {
    c.noalias() = a * b;
    benchmark::DoNotOptimize(c.data());
    benchmark::ClobberMemory();
  }
  state.counters["GFLOP/s"] = benchmark::Counter(2.0 * M * N * K / 1e9, benchmark::Counter::kIsIterationInvariantRate);
  state.SetLabel("Eigen " + std::to_string(Eigen::nbThreads()) + " threads");
}

}  // namespace

// `shape` with the per-problem tile (vkpose) and with the old fixed tile (device_tile).
#define VK_BOTH(run_length, fn, shape, ...)                                                          \
  BENCHMARK_CAPTURE(fn, shape/vkpose, Tile::PerProblem, __VA_ARGS__)                                 \
      ->UseManualTime()->Unit(benchmark::kMillisecond)->run_length;                                  \
  BENCHMARK_CAPTURE(fn, shape/device_tile, Tile::Device, __VA_ARGS__)                                \
      ->UseManualTime()->Unit(benchmark::kMillisecond)->run_length

// UPerNet fpn_bottleneck: 3x3 conv 1024 -> 256 at 120x160 (implicit GEMM M=19200, N=256, K=9216).
BENCHMARK_CAPTURE(vk_conv, conv3x3_1024to256_120x160/vkpose, Tile::PerProblem, 120, 160, 1024, 256, 3)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK_CAPTURE(eigen_gemm, conv3x3_1024to256_120x160/eigen, 19200, 256, 9216)->Unit(benchmark::kMillisecond)->Iterations(2);
// UPerNet fpn_convs: 3x3 conv 256 -> 256 at 120x160 (K=2304).
VK_BOTH(Iterations(3), vk_conv, conv3x3_256to256_120x160, 120, 160, 256, 256, 3);
BENCHMARK_CAPTURE(eigen_gemm, conv3x3_256to256_120x160/eigen, 19200, 256, 2304)->Unit(benchmark::kMillisecond)->Iterations(3);
// The same convolutions by Winograd, as the UPerHead runs them (36 x [1200, Cin] x [Cin, 256]).
VK_BOTH(Iterations(3), vk_winograd, winograd3x3_1024to256_120x160, 120, 160, 1024, 256);
VK_BOTH(Iterations(3), vk_winograd, winograd3x3_256to256_120x160, 120, 160, 256, 256);
// UPerNet lateral 0: 1x1 conv 96 -> 256 at 120x160.
VK_BOTH(MinTime(0.5), vk_conv, conv1x1_96to256_120x160, 120, 160, 96, 256, 1);
BENCHMARK_CAPTURE(eigen_gemm, conv1x1_96to256_120x160/eigen, 19200, 256, 96)->Unit(benchmark::kMillisecond)->MinTime(0.5);
VK_BOTH(MinTime(0.5), vk_matmul, gemm_1024x1024x1024, 1024, 1024, 1024);
BENCHMARK_CAPTURE(eigen_gemm, gemm_1024x1024x1024/eigen, 1024, 1024, 1024)->Unit(benchmark::kMillisecond)->MinTime(0.5);
// Swin-T linear layers at 480x640 (tokens x out x in): qkv, fc1, fc2 of stages 1-4.
VK_BOTH(MinTime(0.5), vk_matmul, swin_s1_qkv_19200x288x96, 19200, 288, 96);
VK_BOTH(MinTime(0.5), vk_matmul, swin_s1_fc1_19200x384x96, 19200, 384, 96);
VK_BOTH(MinTime(0.5), vk_matmul, swin_s1_fc2_19200x96x384, 19200, 96, 384);
VK_BOTH(MinTime(0.5), vk_matmul, swin_s2_fc1_4800x768x192, 4800, 768, 192);
VK_BOTH(MinTime(0.5), vk_matmul, swin_s3_fc1_1200x1536x384, 1200, 1536, 384);
VK_BOTH(MinTime(0.5), vk_matmul, swin_s3_fc2_1200x384x1536, 1200, 384, 1536);
BENCHMARK_CAPTURE(eigen_gemm, swin_s3_fc2_1200x384x1536/eigen, 1200, 384, 1536)->Unit(benchmark::kMillisecond)->MinTime(0.5);
VK_BOTH(MinTime(0.5), vk_matmul, swin_s4_fc1_300x3072x768, 300, 3072, 768);
VK_BOTH(MinTime(0.5), vk_matmul, swin_s4_fc2_300x768x3072, 300, 768, 3072);
// RandLA-Net level-0 shared MLPs (N x 16 neighbours = rows) and per-point layers: narrow N and K.
VK_BOTH(MinTime(0.5), vk_matmul, randla_307200x8x10, 307200, 8, 10);
VK_BOTH(MinTime(0.5), vk_matmul, randla_307200x16x16, 307200, 16, 16);
VK_BOTH(MinTime(0.5), vk_matmul, randla_19200x64x32, 19200, 64, 32);
VK_BOTH(MinTime(0.5), vk_matmul, randla_19200x32x16, 19200, 32, 16);
// Heads: first layer of the shared MLPs over the fused 320-channel point features.
VK_BOTH(MinTime(0.5), vk_matmul, heads_19200x128x320, 19200, 128, 320);
// fp16 storage against fp32 on the model's GEMM shapes, both with the per-problem tile.
#define VK_PRECISIONS(run_length, shape, ...)                                                        \
  BENCHMARK_CAPTURE(vk_conv, shape##_fp16/fp32, Tile::PerProblem, __VA_ARGS__, DType::F32)           \
      ->UseManualTime()->Unit(benchmark::kMillisecond)->run_length;                                  \
  BENCHMARK_CAPTURE(vk_conv, shape##_fp16/vkpose, Tile::PerProblem, __VA_ARGS__, DType::F16)         \
      ->UseManualTime()->Unit(benchmark::kMillisecond)->run_length
VK_PRECISIONS(Iterations(3), conv3x3_256to256_120x160, 120, 160, 256, 256, 3);
VK_PRECISIONS(MinTime(0.5), conv1x1_96to256_120x160, 120, 160, 96, 256, 1);
VK_PRECISIONS(MinTime(0.5), swin_s1_qkv_19200x288x96, 19200, 1, 96, 288, 1);
VK_PRECISIONS(MinTime(0.5), swin_s1_fc2_19200x96x384, 19200, 1, 384, 96, 1);
VK_PRECISIONS(MinTime(0.5), swin_s3_fc1_1200x1536x384, 1200, 1, 384, 1536, 1);
VK_PRECISIONS(MinTime(0.5), randla_307200x16x16, 307200, 1, 16, 16, 1);
VK_PRECISIONS(MinTime(0.5), heads_19200x128x320, 19200, 1, 320, 128, 1);
