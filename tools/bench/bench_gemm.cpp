// GEMM and convolution kernels at SwinDePose's real shapes, timed with GPU timestamps, and
// Eigen's sgemm (same thread count as lavapipe: 2) on the same shapes in the same run.
#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <memory>
#include <random>

#include "engine/device.h"
#include "engine/graph.h"
#include "engine/ops/ops.h"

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

// Runs `prog` once to warm up (pipeline compile), then times each run by its GPU timestamps.
void time_program(benchmark::State& state, Program& prog, double flops) {
  prog.run();
  for (auto _ : state) {
    prog.run();
    state.SetIterationTime(prog.profile().total_ms() / 1e3);
  }
  state.counters["GFLOP/s"] = benchmark::Counter(flops / 1e9, benchmark::Counter::kIsIterationInvariantRate);
  state.SetLabel(GemmTiling::for_device(context().caps()).str());
}

void vk_matmul(benchmark::State& state, int64_t M, int64_t N, int64_t K) {
  Graph g(context(), "bench matmul");
  Tensor a = g.input("a", {DType::F32, {M, K}});
  g.output("c", ops::matmul(g, a, g.constant("b", {K, N}, random_floats(size_t(K * N), 2))));
  auto prog = g.compile({.profile = true});
  prog->write_input("a", random_floats(size_t(M * K), 1));
  time_program(state, *prog, 2.0 * M * N * K);
}

void vk_conv(benchmark::State& state, int64_t H, int64_t W, int64_t Cin, int64_t Cout, int k) {
  Graph g(context(), "bench conv");
  Tensor x = g.input("x", {DType::F32, {H, W, Cin}});
  Tensor w = g.constant("w", {k, k, Cin, Cout}, random_floats(size_t(k * k * Cin * Cout), 2));
  Tensor b = g.constant("b", {Cout}, random_floats(size_t(Cout), 3));
  g.output("y", ops::conv2d(g, x, w, b, ConvParams::same(1, k / 2), {Activation::Relu}));
  auto prog = g.compile({.profile = true});
  prog->write_input("x", random_floats(size_t(H * W * Cin), 1));
  time_program(state, *prog, 2.0 * H * W * Cout * k * k * Cin);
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

// UPerNet fpn_bottleneck: 3x3 conv 1024 -> 256 at 120x160 (implicit GEMM M=19200, N=256, K=9216).
BENCHMARK_CAPTURE(vk_conv, conv3x3_1024to256_120x160/vkpose, 120, 160, 1024, 256, 3)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK_CAPTURE(eigen_gemm, conv3x3_1024to256_120x160/eigen, 19200, 256, 9216)->Unit(benchmark::kMillisecond)->Iterations(2);
// UPerNet fpn_convs: 3x3 conv 256 -> 256 at 120x160 (K=2304).
BENCHMARK_CAPTURE(vk_conv, conv3x3_256to256_120x160/vkpose, 120, 160, 256, 256, 3)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK_CAPTURE(eigen_gemm, conv3x3_256to256_120x160/eigen, 19200, 256, 2304)->Unit(benchmark::kMillisecond)->Iterations(3);
// UPerNet lateral 0: 1x1 conv 96 -> 256 at 120x160.
BENCHMARK_CAPTURE(vk_conv, conv1x1_96to256_120x160/vkpose, 120, 160, 96, 256, 1)->UseManualTime()->Unit(benchmark::kMillisecond)->MinTime(1.0);
BENCHMARK_CAPTURE(eigen_gemm, conv1x1_96to256_120x160/eigen, 19200, 256, 96)->Unit(benchmark::kMillisecond)->MinTime(1.0);
BENCHMARK_CAPTURE(vk_matmul, gemm_1024x1024x1024/vkpose, 1024, 1024, 1024)->UseManualTime()->Unit(benchmark::kMillisecond)->MinTime(1.0);
BENCHMARK_CAPTURE(eigen_gemm, gemm_1024x1024x1024/eigen, 1024, 1024, 1024)->Unit(benchmark::kMillisecond)->MinTime(1.0);
// Swin-T stage 1 qkv projection (K = 96) and stage 3 fc2 (K = 1536).
BENCHMARK_CAPTURE(vk_matmul, swin_s1_qkv_19200x288x96/vkpose, 19200, 288, 96)->UseManualTime()->Unit(benchmark::kMillisecond)->MinTime(1.0);
BENCHMARK_CAPTURE(eigen_gemm, swin_s1_qkv_19200x288x96/eigen, 19200, 288, 96)->Unit(benchmark::kMillisecond)->MinTime(1.0);
BENCHMARK_CAPTURE(vk_matmul, swin_s3_fc2_1280x384x1536/vkpose, 1280, 384, 1536)->UseManualTime()->Unit(benchmark::kMillisecond)->MinTime(1.0);
BENCHMARK_CAPTURE(eigen_gemm, swin_s3_fc2_1280x384x1536/eigen, 1280, 384, 1536)->Unit(benchmark::kMillisecond)->MinTime(1.0);
