// Elementwise ops, LayerNorm and softmax against the references, on odd sizes.
#include <cmath>

#include "core/error.h"
#include "engine/graph.h"
#include "engine/ops/ops.h"
#include "tests/reference_ops.h"
#include "tests/vk_test.h"

namespace vkpose::test {
namespace {

TEST_F(VkTest, AddMatchesReference) {
  for (int64_t n : {1, 3, 4, 1021, 4099}) {
    auto x = random_floats(size_t(n), 21), y = random_floats(size_t(n), 22);
    Graph g(ctx(), "add");
    Tensor tx = g.input("x", {DType::F32, {n}}), ty = g.input("y", {DType::F32, {n}});
    g.output("z", ops::add(g, tx, ty));
    auto prog = g.compile();
    prog->write_input("x", x);
    prog->write_input("y", y);
    prog->run();
    std::vector<double> want(static_cast<size_t>(n));
    for (int64_t i = 0; i < n; ++i) want[i] = double(x[i]) + y[i];
    expect_near_all(prog->output_f32("z"), want, 1e-7, 1e-7, "add n=" + std::to_string(n));
  }
}

TEST_F(VkTest, ActivationsMatchReference) {
  const int64_t n = 3 * 1031;
  auto x = random_floats(size_t(n), 23, -6.f, 6.f);
  struct Case {
    Activation act;
    double (*ref)(double);
  } cases[] = {{Activation::Relu, [](double v) { return ref_relu(v); }},
               {Activation::LeakyRelu, [](double v) { return ref_leaky_relu(v, 0.2); }},
               {Activation::Gelu, [](double v) { return ref_gelu(v); }}};
  for (const Case& c : cases) {
    Graph g(ctx(), "act");
    Tensor tx = g.input("x", {DType::F32, {3, 1031}});
    g.output("y", ops::activate(g, tx, {c.act, 0.2f}));
    auto prog = g.compile();
    prog->write_input("x", x);
    prog->run();
    std::vector<double> want(static_cast<size_t>(n));
    for (int64_t i = 0; i < n; ++i) want[i] = c.ref(x[i]);
    // The GELU erf approximation is good to 1.5e-7 absolute.
    expect_near_all(prog->output_f32("y"), want, 1e-6, 1e-6, activation_name(c.act));
  }
}

TEST_F(VkTest, AddShapeMismatchIsAnError) {
  Graph g(ctx(), "bad");
  Tensor x = g.input("x", {DType::F32, {4, 5}}), y = g.input("y", {DType::F32, {5, 4}});
  EXPECT_THROW(ops::add(g, x, y), Error);
}

TEST_F(VkTest, LayerNormMatchesReference) {
  // C % 4 == 0 takes the vec4 path, other C the scalar one; row counts are not multiples of the
  // workgroup, channel counts not multiples of the 4-fetch unroll.
  struct Case { int64_t rows, C; } cases[] = {{1, 1}, {97, 96}, {65, 131}, {3, 768}, {130, 4}, {7, 6}, {67, 20}, {66, 384}};
  for (auto c : cases) {
    auto x = random_floats(size_t(c.rows * c.C), 31, -3.f, 5.f);
    auto gm = random_floats(size_t(c.C), 32, 0.5f, 1.5f), bt = random_floats(size_t(c.C), 33);
    Graph g(ctx(), "ln");
    Tensor tx = g.input("x", {DType::F32, {c.rows, c.C}});
    g.output("y", ops::layer_norm(g, tx, g.constant("g", {c.C}, gm), g.constant("b", {c.C}, bt), 1e-5f));
    auto prog = g.compile();
    prog->write_input("x", x);
    prog->run();
    expect_near_all(prog->output_f32("y"), ref_layer_norm(x, gm, bt, c.rows, c.C, 1e-5), 1e-5, 1e-5,
                    "layer_norm " + std::to_string(c.rows) + "x" + std::to_string(c.C));
  }
}

TEST_F(VkTest, SoftmaxMatchesReference) {
  // C % 4 == 0 takes the vec4 path (1000, 8, 48), other C the scalar one.
  struct Case { int64_t rows, C; } cases[] = {{1, 1}, {70, 49}, {129, 5}, {2, 1000}, {67, 8}, {3, 7}, {65, 48}};
  for (auto c : cases) {
    auto x = random_floats(size_t(c.rows * c.C), 41, -20.f, 20.f);
    Graph g(ctx(), "softmax");
    Tensor tx = g.input("x", {DType::F32, {c.rows, c.C}});
    g.output("y", ops::softmax(g, tx));
    auto prog = g.compile();
    prog->write_input("x", x);
    prog->run();
    expect_near_all(prog->output_f32("y"), ref_softmax(x, c.rows, c.C), 1e-7, 1e-5,
                    "softmax " + std::to_string(c.rows) + "x" + std::to_string(c.C));
  }
}

}  // namespace
}  // namespace vkpose::test
