// The blurring MeanShift of the pose voting (src/pose/mean_shift.cpp) at M = 2000 and 10000
// votes: a dominant cluster, a second one and outliers, like centre votes. The iteration count
// is fixed (max_iter) so every run does the same work; the counter is pair-kernel evaluations
// per second ("Gpair/s"). Reference timing of weights_converter/reference/postprocess.py
// (torch float32, CPU) at the same sizes is noted in the lead's report, measured separately.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "src/pose/mean_shift.h"

namespace {

std::vector<Eigen::Vector3f> votes(int m) {
  std::mt19937 rng(7);
  std::normal_distribution<float> n(0, 0.01f);
  std::uniform_real_distribution<float> u(-0.2f, 0.2f);
  std::vector<Eigen::Vector3f> p;
  for (int i = 0; i < m; ++i) {
    if (i % 10 < 7) p.emplace_back(0.1f + n(rng), n(rng), 0.9f + n(rng));
    else if (i % 10 < 9) p.emplace_back(0.16f + n(rng), 0.03f + n(rng), 0.95f + n(rng));
    else p.emplace_back(u(rng), u(rng), 1.f + u(rng));
  }
  return p;
}

void BM_MeanShift(benchmark::State& state) {
  const int m = int(state.range(0));
  const auto p = votes(m);
  const vkpose::MeanShiftOptions o{0.04f, 9};  // exactly 10 iterations
  int iterations = 0;
  for (auto _ : state) {
    const auto r = vkpose::mean_shift(p, o);
    iterations = r.iterations;
    benchmark::DoNotOptimize(r.mode);
  }
  // per iteration: m(m-1)/2 kernel pairs, plus one m² neighbour count at the end
  const double pairs = double(iterations) * m * (m - 1) / 2 + double(m) * m;
  state.counters["Gpair/s"] = benchmark::Counter(pairs * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["iters"] = iterations;
}

}  // namespace

BENCHMARK(BM_MeanShift)->Name("mean_shift/M2000/vkpose")->Arg(2000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MeanShift)->Name("mean_shift/M10000/vkpose")->Arg(10000)->Unit(benchmark::kMillisecond)->Iterations(2);
