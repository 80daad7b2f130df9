// Pipelines created ahead of recording, in parallel: PipelineStore::prepare and the planning pass
// of Graph::compile.
#include <functional>

#include "core/error.h"
#include "engine/graph.h"
#include "engine/ops/knn.h"
#include "engine/ops/ops.h"
#include "engine/ops/winograd.h"
#include "engine/pipeline.h"
#include "tests/device_variants.h"
#include "tests/vk_test.h"

namespace vkpose::test {
namespace {

const auto S = BindingType::Storage, T = BindingType::UniformTexel;

// A context of its own, so the store starts empty (the shared one has what earlier tests made).
struct FreshContext {
  Context context;
  ~FreshContext() {
    for (const auto& m : context.take_validation_messages()) ADD_FAILURE() << m;
  }
};

TEST_F(VkTest, PrepareCreatesEachDistinctPipelineOnceAndGetReturnsIt) {
  FreshContext fresh;
  PipelineStore& store = fresh.context.pipelines();
  const PipelineDesc scan{"prefix_sum", {S, S}, 4, {256}};
  const PipelineDesc relu{"elementwise", {S, S, S}, 8, {64, 1, 1, 4}}, gelu{"elementwise", {S, S, S}, 8, {64, 1, 3, 4}};
  EXPECT_EQ(store.prepare({scan, relu, scan, gelu, relu}), 3u);
  EXPECT_EQ(store.size(), 3u);
  EXPECT_EQ(store.prepare({gelu, scan}), 0u);
  for (const PipelineDesc* d : {&scan, &relu, &gelu}) {
    const Pipeline& p = store.get(*d);
    EXPECT_FALSE(*d < p.desc || p.desc < *d) << d->shader;
    EXPECT_NE(p.pipeline, VkPipeline(VK_NULL_HANDLE)) << d->shader;
  }
  EXPECT_EQ(&store.get(relu), &store.get(relu));
  EXPECT_EQ(store.created_on_request(), 0u);
}

TEST_F(VkTest, PrepareLeavesARefusedPipelineToGetAndItsOneLineError) {
  FreshContext fresh;
  Context& c = fresh.context;
  const PipelineDesc knn{"knn", {T, T, S, S, S}, 12, {64, 16, 0, 4}}, scan{"prefix_sum", {S, S}, 4, {256}};
  const std::string want = "device '" + c.caps().name +
                           "' cannot run kernel 'knn': needs subgroup vote operations in compute shaders; the "
                           "device reports basic";
  ScopedCaps caps(c, [](DeviceCaps& d) { d.subgroup_ops = VK_SUBGROUP_FEATURE_BASIC_BIT; });
  EXPECT_EQ(c.pipelines().prepare({knn, scan}), 1u);  // the one the device can run
  EXPECT_EQ(error_of([&] { c.pipelines().get(knn); }), want);
  EXPECT_NO_THROW(c.pipelines().get(scan));
}

// Matmuls with every epilogue, a Winograd convolution (three kernels), a grid k-NN (a fill and
// five kernels) and a layer norm: the planning pass must see every pipeline the recording asks
// for, and record nothing itself.
std::unique_ptr<Program> compile_mixed_graph(Context& c) {
  Graph g(c, "mixed");
  Tensor x = g.input("x", {DType::F32, {37, 24}});
  Tensor w = g.constant("w", {24, 24}, random_floats(24 * 24, 5));
  Tensor bias = g.constant("bias", {24}, random_floats(24, 6));
  Tensor y = ops::matmul(g, x, w, bias, {Activation::Relu});
  y = ops::matmul(g, y, w, {}, {Activation::Gelu}, "", x);
  y = ops::layer_norm(g, y, g.constant("gamma", {24}, random_floats(24, 7)), g.constant("beta", {24}, random_floats(24, 8)));
  Tensor image = g.input("image", {DType::F32, {9, 11, 8}});
  Tensor conv = ops::conv3x3_winograd(g, image, random_floats(9 * 8 * 8, 9), {}, {Activation::LeakyRelu}, "conv");
  Tensor points = g.input("points", {DType::F32, {300, 4}});
  g.output("y", y);
  g.output("conv", conv);
  g.output("neighbours", g.add1(std::make_unique<Knn>(8, Knn::Method::Grid), {points, points}, "knn"));
  return g.compile();
}

TEST_F(VkTest, PlanningPassCreatesEveryPipelineAndRecordsNothing) {
  std::vector<std::vector<float>> outputs[2];
  size_t dispatches[2], barriers[2];
  for (int run = 0; run < 2; ++run) {
    // Run 0 creates every pipeline in the planning pass; run 1 finds them all made (the same
    // recording as one without a planning pass) and must record exactly the same list.
    FreshContext fresh;
    Context& c = fresh.context;
    if (run == 1) compile_mixed_graph(c);
    const size_t before = c.pipelines().size();
    auto prog = compile_mixed_graph(c);
    EXPECT_EQ(c.pipelines().created_on_request(), 0u);
    if (run == 1) {
      EXPECT_EQ(c.pipelines().size(), before);
    }
    prog->write_input("x", random_floats(37 * 24, 10));
    prog->write_input("image", random_floats(9 * 11 * 8, 11));
    std::vector<float> points = random_floats(300 * 4, 12, 0.f, 1.f);
    prog->write_input("points", points);
    prog->run();
    for (const char* name : {"y", "conv"}) outputs[run].push_back(prog->output_f32(name));
    std::vector<int32_t> nei(prog->output_desc("neighbours").numel());
    prog->read_output("neighbours", nei.data(), nei.size() * 4);
    outputs[run].push_back(std::vector<float>(nei.begin(), nei.end()));
    dispatches[run] = prog->dispatch_count();
    barriers[run] = prog->barrier_count();
  }
  EXPECT_EQ(dispatches[0], dispatches[1]);
  {  // and what the planning pass saw is recorded once, not twice
    FreshContext fresh;
    Graph g(fresh.context, "one matmul");
    g.output("y", ops::matmul(g, g.input("a", {DType::F32, {5, 8}}), g.input("b", {DType::F32, {8, 4}})));
    EXPECT_EQ(g.compile()->dispatch_count(), 1u);
  }
  EXPECT_EQ(barriers[0], barriers[1]);
  for (size_t i = 0; i < outputs[0].size(); ++i) EXPECT_EQ(outputs[0][i], outputs[1][i]) << "output " << i;
}

}  // namespace
}  // namespace vkpose::test
