// The start-up trace's summary (VKPOSE_STARTUP_TRACE): what it counts and how it adds up.
#include <gtest/gtest.h>

#include <cstdlib>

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
  trace.add_phase("device", 10);
  trace.add_phase("weight upload", 4);
  trace.add_phase("weight upload", 2);
  trace.add_pipeline({"gemm", {}, 80, {64, 32}}, 100);
  trace.add_pipeline({"gemm", {}, 80, {64, 16}}, 60);
  trace.add_pipeline({"knn", {}, 12, {64}}, 20);
  trace.add_pipeline_batch(3, 95);
  trace.add_run("net", 500);
  trace.add_run("net", 120);
  trace.add_run("net", 100);
  const std::string s = trace.summary();
  EXPECT_TRUE(has(s, "device 10 ms, weight upload 6 ms (2x)")) << s;
  EXPECT_TRUE(has(s, "pipelines: 3 created from 2 SPIR-V modules (1 specialization variants), 180 ms summed; "
                     "3 of them in 1 parallel batches, 95 ms wall")) << s;
  EXPECT_TRUE(has(s, "    gemm: 2 x, 160 ms (80 ms each)\n    knn: 1 x")) << s;  // slowest shader first
  EXPECT_TRUE(has(s, "    gemm {64,16} 60 ms")) << s;                           // level 2: every pipeline
  EXPECT_TRUE(has(s, "run 'net': first 500 ms, later 110 ms on average over 2")) << s;
}

}  // namespace
}  // namespace vkpose
