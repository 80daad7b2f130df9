// RelativePosition against the plain C++ reference on odd sizes.
#include "core/error.h"
#include "engine/graph.h"
#include "engine/ops/relative_position.h"
#include "tests/reference_points.h"
#include "tests/vk_test.h"

namespace vkpose::test {
namespace {

TEST_F(VkTest, RelativePositionMatchesReference) {
  struct Case { int64_t points, rows, k; } cases[] = {{1, 1, 1}, {1031, 1031, 16}, {301, 75, 16}, {97, 13, 5}};
  for (auto c : cases) {
    auto xyz = random_floats(size_t(c.points * 3), 12, -2.f, 2.f);
    auto idx = random_indices(size_t(c.rows * c.k), int32_t(c.points), 13);
    Graph g(ctx(), "relpos");
    Tensor tx = g.input("xyz", {DType::F32, {c.points, 3}}), ti = g.input("i", {DType::I32, {c.rows, c.k}});
    Tensor out = ops::relative_position(g, tx, ti);
    EXPECT_EQ(g.desc(out).shape, (Shape{c.rows, c.k, 10}));
    g.output("y", out);
    auto prog = g.compile();
    prog->write_input("xyz", xyz);
    prog->write_input("i", idx);
    prog->run();
    // Differences are exact in fp32 up to one rounding; the distance up to a few ulps.
    expect_near_all(prog->output_f32("y"), ref_relative_position(xyz, idx, c.rows, c.k), 1e-6, 1e-6,
                    "relative_position rows=" + std::to_string(c.rows));
  }
}

TEST_F(VkTest, RelativePositionRejectsBadShapes) {
  Graph g(ctx(), "bad");
  Tensor xyz = g.input("xyz", {DType::F32, {10, 3}}), xy = g.input("xy", {DType::F32, {10, 2}});
  Tensor many = g.input("many", {DType::I32, {11, 16}}), fidx = g.input("f", {DType::F32, {10, 16}});
  EXPECT_THROW(ops::relative_position(g, xy, g.input("i", {DType::I32, {10, 16}})), Error);
  EXPECT_THROW(ops::relative_position(g, xyz, many), Error);
  EXPECT_THROW(ops::relative_position(g, xyz, fidx), Error);
}

}  // namespace
}  // namespace vkpose::test
