// The runtime under stress: a run retried after a GPU timeout, two threads on one Context, and
// timestamps that never add up to more than the wall time.
#include <thread>

#include "core/clock.h"
#include "engine/error.h"
#include "engine/graph.h"
#include "engine/ops/ops.h"
#include "tests/reference_ops.h"
#include "tests/vk_test.h"

namespace vkpose::test {
namespace {

// A retry after a timeout waits for the pending submission instead of resetting its fence
// (VUID-vkResetFences-pFences-01123) or resubmitting its command buffer; the fixture fails the
// test on any validation message.
TEST_F(VkTest, RunAfterTimeoutWaitsForThePendingWorkAndSucceeds) {
  const int64_t n = 384;
  const auto a = random_floats(n * n, 301), b = random_floats(n * n, 302);
  Graph g(ctx(), "retried graph");
  Tensor x = g.input("a", {DType::F32, {n, n}});
  g.output("c", ops::matmul(g, x, g.constant("b", {n, n}, b)));
  auto prog = g.compile();
  prog->write_input("a", a);
  int timeouts = 0;
  for (int attempt = 0; attempt < 2; ++attempt) {
    try {
      prog->run(1);  // 1 ns: the second attempt finds the first submission still running
    } catch (const DeviceError& e) {
      EXPECT_EQ(e.vk_result(), VK_TIMEOUT);
      EXPECT_NE(std::string(e.what()).find("retried graph"), std::string::npos) << e.what();
      ++timeouts;
    }
  }
  EXPECT_GE(timeouts, 1) << "a 113 MFLOP GEMM finished within 1 ns";
  prog->run();
  expect_near_all(prog->output_f32("c"), ref_matmul(a, b, nullptr, n, n, n), 1e-3, 1e-4, "after the timeout");
}

// Two estimators' worth of work on one Context from two threads: queue submission, allocation
// and pipeline creation lock inside the Context; each thread owns its Program.
TEST_F(VkTest, TwoThreadsShareOneContext) {
  auto work = [&](uint32_t seed, int64_t m, int64_t n, int64_t k, std::string* failure) {
    try {
      const auto a = random_floats(size_t(m * k), seed), b = random_floats(size_t(k * n), seed + 1);
      Graph g(ctx(), "thread " + std::to_string(seed));
      Tensor x = g.input("a", {DType::F32, {m, k}});
      g.output("c", ops::matmul(g, x, g.constant("b", {k, n}, b)));
      auto prog = g.compile();
      const std::vector<double> want = ref_matmul(a, b, nullptr, m, n, k);
      for (int i = 0; i < 4; ++i) {
        prog->write_input("a", a);
        prog->run();
        const std::vector<float> got = prog->output_f32("c");
        for (size_t j = 0; j < got.size(); ++j)
          if (!(std::abs(got[j] - want[j]) <= 1e-3 + 1e-4 * std::abs(want[j]))) {
            *failure = "thread " + std::to_string(seed) + ": element " + std::to_string(j) + " is " +
                       std::to_string(got[j]) + ", want " + std::to_string(want[j]);
            return;
          }
      }
    } catch (const std::exception& e) {
      *failure = e.what();
    }
  };
  std::string f1, f2;
  std::thread t1(work, 401u, 97, 33, 45, &f1), t2(work, 501u, 130, 17, 61, &f2);
  t1.join();
  t2.join();
  EXPECT_EQ(f1, "");
  EXPECT_EQ(f2, "");
}

// End-of-dispatch timestamps: each dispatch is charged the time since the previous one ended,
// so the sum is the span of the dispatches, within the host's wall time around run().
TEST_F(VkTest, DispatchTimesAddUpToNoMoreThanTheWallTime) {
  if (!ctx().caps().timestamps) GTEST_SKIP() << "device has no timestamps";
  Graph g(ctx(), "timed");
  Tensor x = g.input("x", {DType::F32, {256, 128}});
  Tensor w = g.constant("w", {128, 128}, random_floats(128 * 128, 601));
  Tensor y = x;
  for (int i = 0; i < 4; ++i) y = ops::matmul(g, y, w, {}, {Activation::Relu});
  g.output("y", y);
  auto prog = g.compile({.profile = true});
  prog->write_input("x", random_floats(256 * 128, 602));
  prog->run();  // the first run compiles the shaders on a CPU device
  const auto t0 = Clock::now();
  prog->run();
  const double wall_ms = ms_since(t0);
  const Profile p = prog->profile();
  ASSERT_EQ(p.dispatches.size(), 4u);
  for (const auto& d : p.dispatches) EXPECT_GT(d.ms, 0.0);
  EXPECT_LE(p.total_ms(), wall_ms) << p.table();
}

}  // namespace
}  // namespace vkpose::test
