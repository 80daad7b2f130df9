// SoftmaxPool against the plain C++ reference on odd sizes (vec4 and scalar channel paths).
#include "core/error.h"
#include "engine/graph.h"
#include "engine/ops/softmax_pool.h"
#include "tests/reference_points.h"
#include "tests/vk_test.h"

namespace vkpose::test {
namespace {

TEST_F(VkTest, SoftmaxPoolMatchesReference) {
  struct Case { int64_t rows, k, c; } cases[] = {{1, 1, 1}, {1031, 16, 4}, {301, 16, 13}, {77, 16, 64}, {9, 5, 7}};
  for (auto c : cases) {
    const size_t n = size_t(c.rows * c.k * c.c);
    auto x = random_floats(n, 14, -3.f, 3.f), s = random_floats(n, 15, -30.f, 30.f);
    Graph g(ctx(), "softmax_pool");
    Tensor tx = g.input("x", {DType::F32, {c.rows, c.k, c.c}}), ts = g.input("s", {DType::F32, {c.rows, c.k, c.c}});
    Tensor out = ops::softmax_pool(g, tx, ts);
    EXPECT_EQ(g.desc(out).shape, (Shape{c.rows, c.c}));
    g.output("y", out);
    auto prog = g.compile();
    prog->write_input("x", x);
    prog->write_input("s", s);
    prog->run();
    expect_near_all(prog->output_f32("y"), ref_softmax_pool(x, s, c.rows, c.k, c.c), 1e-6, 1e-5,
                    "softmax_pool rows=" + std::to_string(c.rows) + " K=" + std::to_string(c.k) +
                        " C=" + std::to_string(c.c));
  }
}

TEST_F(VkTest, SoftmaxPoolRejectsBadShapes) {
  Graph g(ctx(), "bad");
  Tensor x = g.input("x", {DType::F32, {10, 16, 8}}), s = g.input("s", {DType::F32, {10, 16, 4}});
  Tensor flat = g.input("flat", {DType::F32, {160, 8}});
  EXPECT_THROW(ops::softmax_pool(g, x, s), Error);
  EXPECT_THROW(ops::softmax_pool(g, flat, flat), Error);
}

}  // namespace
}  // namespace vkpose::test
