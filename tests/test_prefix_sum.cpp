// The exclusive prefix sum op against std::exclusive_scan on sizes that are not multiples of the
// ivec4 chunk or the 256-invocation workgroup.
#include <numeric>
#include <random>

#include "core/error.h"
#include "engine/graph.h"
#include "engine/ops/prefix_sum.h"
#include "tests/vk_test.h"

namespace vkpose::test {
namespace {

TEST_F(VkTest, ExclusiveScanMatchesStd) {
  std::mt19937 rng(3);
  for (int64_t n : {1, 3, 4, 255, 1025, 4099, 70001}) {
    std::vector<int32_t> x(static_cast<size_t>(n));
    for (int32_t& v : x) v = int32_t(rng() % 100) - (rng() % 7 == 0 ? 50 : 0);
    Graph g(ctx(), "scan");
    g.output("y", ops::exclusive_scan(g, g.input("x", {DType::I32, {n}})));
    auto prog = g.compile();
    prog->write_input("x", x.data(), x.size() * 4);
    prog->run();
    std::vector<int32_t> y(x.size()), want(x.size());
    prog->read_output("y", y.data(), y.size() * 4);
    std::exclusive_scan(x.begin(), x.end(), want.begin(), 0);
    EXPECT_EQ(y, want) << "n=" << n;
  }
}

TEST_F(VkTest, ExclusiveScanRejectsBadShapes) {
  Graph g(ctx(), "bad");
  EXPECT_THROW(ops::exclusive_scan(g, g.input("f", {DType::F32, {8}})), Error);
  EXPECT_THROW(ops::exclusive_scan(g, g.input("m", {DType::I32, {2, 4}})), Error);
}

}  // namespace
}  // namespace vkpose::test
