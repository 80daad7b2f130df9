// Concat (with gathered parts) and GatherMax against the plain C++ references, on odd sizes, in
// both the vec4 and the scalar paths of shaders/gather_rows.comp.
#include <cstring>

#include "core/error.h"
#include "engine/graph.h"
#include "engine/ops/gather.h"
#include "tests/reference_points.h"
#include "tests/vk_test.h"

namespace vkpose::test {
namespace {

TEST_F(VkTest, ConcatWithGatheredPartsMatchesReference) {
  struct Case { int64_t rows, m, ca, cb, cc; } cases[] = {{1, 1, 1, 1, 1}, {1031, 77, 5, 7, 4}, {263, 300, 8, 12, 4}, {65, 3, 16, 3, 9}};
  for (auto c : cases) {
    auto a = random_floats(size_t(c.rows * c.ca), 1), b = random_floats(size_t(c.m * c.cb), 2),
         d = random_floats(size_t(c.rows * c.cc), 3);
    auto idx = random_indices(size_t(c.rows), int32_t(c.m), 4);
    Graph g(ctx(), "concat");
    Tensor ta = g.input("a", {DType::F32, {c.rows, c.ca}}), tb = g.input("b", {DType::F32, {c.m, c.cb}});
    Tensor td = g.input("d", {DType::F32, {c.rows, c.cc}}), ti = g.input("i", {DType::I32, {c.rows}});
    Tensor out = ops::concat(g, {{ta}, {tb, ti}, {td}});
    EXPECT_EQ(g.desc(out).shape, (Shape{c.rows, c.ca + c.cb + c.cc}));
    g.output("y", out);
    auto prog = g.compile();
    prog->write_input("a", a);
    prog->write_input("b", b);
    prog->write_input("d", d);
    prog->write_input("i", idx);
    prog->run();
    auto want = ref_concat({{&a, c.ca}, {&b, c.cb, &idx}, {&d, c.cc}}, c.rows);
    expect_near_all(prog->output_f32("y"), want, 0, 0, "concat rows=" + std::to_string(c.rows));
  }
}

TEST_F(VkTest, GatherRowsKeepsTheIndexShape) {
  const int64_t m = 50, r = 37, k = 16, cch = 8;
  auto x = random_floats(size_t(m * cch), 5);
  auto idx = random_indices(size_t(r * k), int32_t(m), 6);
  Graph g(ctx(), "gather");
  Tensor tx = g.input("x", {DType::F32, {m, cch}}), ti = g.input("i", {DType::I32, {r, k}});
  Tensor out = ops::gather_rows(g, tx, ti);
  EXPECT_EQ(g.desc(out).shape, (Shape{r, k, cch}));
  g.output("y", out);
  auto prog = g.compile();
  prog->write_input("x", x);
  prog->write_input("i", idx);
  prog->run();
  expect_near_all(prog->output_f32("y"), ref_concat({{&x, cch, &idx}}, r * k), 0, 0, "gather_rows");
}

// More than 65535 workgroups: the grid is split over y (engine/ops/grid.h).
TEST_F(VkTest, GatherRowsOnALargeGridMatchesReference) {
  const int64_t m = 1000, rows = 65535 * 64 + 4099;
  auto x = random_floats(size_t(m), 7);
  auto idx = random_indices(size_t(rows), int32_t(m), 8);
  Graph g(ctx(), "gather large");
  Tensor tx = g.input("x", {DType::F32, {m, 1}}), ti = g.input("i", {DType::I32, {rows}});
  g.output("y", ops::gather_rows(g, tx, ti));
  auto prog = g.compile();
  prog->write_input("x", x);
  prog->write_input("i", idx);
  prog->run();
  expect_near_all(prog->output_f32("y"), ref_concat({{&x, 1, &idx}}, rows), 0, 0, "gather_rows large");
}

TEST_F(VkTest, GatherIndicesOutsideTheSourceAreClamped) {
  const int64_t m = 9, cch = 4;
  auto x = random_floats(size_t(m * cch), 9);
  std::vector<int32_t> idx = {-5, 3, int32_t(m) + 3};
  Graph g(ctx(), "gather clamp");
  Tensor tx = g.input("x", {DType::F32, {m, cch}}), ti = g.input("i", {DType::I32, {3}});
  g.output("y", ops::gather_rows(g, tx, ti));
  auto prog = g.compile();
  prog->write_input("x", x);
  prog->write_input("i", idx);
  prog->run();
  std::vector<int32_t> clamped = {0, 3, int32_t(m) - 1};
  expect_near_all(prog->output_f32("y"), ref_concat({{&x, cch, &clamped}}, 3), 0, 0, "gather clamp");
}

TEST_F(VkTest, GatherMaxMatchesReference) {
  struct Case { int64_t rows, m, k, c; } cases[] = {{1, 1, 1, 1}, {257, 1031, 16, 13}, {300, 1200, 16, 64}, {75, 300, 3, 4}};
  for (auto c : cases) {
    auto x = random_floats(size_t(c.m * c.c), 10);
    auto idx = random_indices(size_t(c.rows * c.k), int32_t(c.m), 11);
    Graph g(ctx(), "gather_max");
    Tensor tx = g.input("x", {DType::F32, {c.m, c.c}}), ti = g.input("i", {DType::I32, {c.rows, c.k}});
    g.output("y", ops::gather_max(g, tx, ti));
    auto prog = g.compile();
    prog->write_input("x", x);
    prog->write_input("i", idx);
    prog->run();
    expect_near_all(prog->output_f32("y"), ref_gather_max(x, c.c, idx, c.rows, c.k), 0, 0,
                    "gather_max rows=" + std::to_string(c.rows) + " C=" + std::to_string(c.c));
  }
}

TEST_F(VkTest, ConcatAndGatherMaxRejectBadShapes) {
  Graph g(ctx(), "bad");
  Tensor a = g.input("a", {DType::F32, {10, 4}}), b = g.input("b", {DType::F32, {11, 4}});
  Tensor i10 = g.input("i", {DType::I32, {10, 16}}), f10 = g.input("f", {DType::F32, {10}});
  EXPECT_THROW(ops::concat(g, {{a}, {b}}), Error);          // 10 vs 11 rows
  EXPECT_THROW(ops::concat(g, {{a}, {b, f10}}), Error);     // float index
  EXPECT_THROW(ops::concat(g, {{a}, {b, i10}}), Error);     // 10 vs 160 rows
  EXPECT_THROW(ops::gather_max(g, b, f10), Error);          // float, rank-1 index
  try {
    ops::concat(g, {{a}, {b}});
  } catch (const Error& e) {
    EXPECT_NE(std::strstr(e.what(), "concat"), nullptr) << e.what();
    EXPECT_NE(std::strstr(e.what(), "11 rows"), nullptr) << e.what();
  }
}

}  // namespace
}  // namespace vkpose::test
