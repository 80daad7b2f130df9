// The start-up trace's summary (VKPOSE_STARTUP_TRACE): what it counts and how it adds up.
#include <gtest/gtest.h>

#include <cstdlib>
#include <ctime>
#include <thread>

#include "engine/pipeline.h"
#include "engine/startup_trace.h"

namespace vkpose {
namespace {

bool has(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

TEST(StartupTrace, OffUnlessAskedFor) {
  unsetenv("VKPOSE_STARTUP_TRACE");
  EXPECT_FALSE(StartupTrace().enabled());
  setenv("VKPOSE_STARTUP_TRACE", "0", 1);
  EXPECT_FALSE(StartupTrace().enabled());
  unsetenv("VKPOSE_STARTUP_TRACE");
}

TEST(StartupTrace, CountsModulesVariantsPhasesAndFirstRuns) {
  setenv("VKPOSE_STARTUP_TRACE", "2", 1);
  StartupTrace trace;
  unsetenv("VKPOSE_STARTUP_TRACE");
  ASSERT_TRUE(trace.enabled());
  trace.add_phase("device", 10, 9);
  trace.add_phase("weight upload", 4, 7);
  trace.add_phase("weight upload", 2, 3);
  trace.add_pipeline({"gemm", {}, 80, {64, 32}}, 100);
  trace.add_pipeline({"gemm", {}, 80, {64, 16}}, 60);
  trace.add_pipeline({"knn", {}, 12, {64}}, 20);
  trace.add_pipeline_batch(3, 95);
  trace.add_run("net", 500);
  trace.add_run("net", 120);
  trace.add_run("net", 100);
  const std::string s = trace.summary();
  EXPECT_TRUE(has(s, "  device 10 ms (CPU 9 ms)\n  weight upload 6 ms (CPU 10 ms, 2x)\n")) << s;
  EXPECT_TRUE(has(s, "pipelines: 3 created from 2 SPIR-V modules (1 specialization variants), 180 ms summed; "
                     "3 of them in 1 parallel batches, 95 ms wall")) << s;
  EXPECT_TRUE(has(s, "    gemm: 2 x, 160 ms (80 ms each)\n    knn: 1 x")) << s;  // slowest shader first
  EXPECT_TRUE(has(s, "    gemm {64,16} 60 ms")) << s;                           // level 2: every pipeline
  EXPECT_TRUE(has(s, "run 'net': first 500 ms, later 110 ms on average over 2")) << s;
}

TEST(StartupTrace, PhaseClockCountsTheProcessCpuOfEveryThread) {
  setenv("VKPOSE_STARTUP_TRACE", "1", 1);
  StartupTrace trace;
  unsetenv("VKPOSE_STARTUP_TRACE");
  const PhaseClock clock;
  // Two threads busy for at least 30 ms of CPU each: the phase's CPU time counts both.
  auto thread_cpu_ms = [] {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return double(t.tv_sec) * 1e3 + double(t.tv_nsec) * 1e-6;
  };
  auto spin = [&] {
    const double until = thread_cpu_ms() + 30;
    volatile double x = 0;
    while (thread_cpu_ms() < until) x = x + 1;
  };
  std::thread other(spin);
  spin();
  other.join();
  EXPECT_GE(clock.cpu_ms(), 60.0);
  clock.add_to(trace, "spin");
  EXPECT_TRUE(has(trace.summary(), "  spin ")) << trace.summary();
}

}  // namespace
}  // namespace vkpose
