// fp16 storage, fp32 arithmetic (the kernels' `.f16` modules): every op the network stores in fp16
// against the plain C++ references on fp16-rounded inputs, on the texel and the storage-buffer
// read paths, within the output's own fp16 rounding (tests/half_check.h); each case also shows
// that the run differs from fp32 and that the bound would catch a truncating conversion.
#include <cmath>

#include "engine/graph.h"
#include "engine/half.h"
#include "engine/ops/gather.h"
#include "engine/ops/ops.h"
#include "engine/ops/read_path.h"
#include "engine/ops/relative_position.h"
#include "engine/ops/resample.h"
#include "engine/ops/softmax_pool.h"
#include "engine/ops/window_attention.h"
#include "engine/ops/winograd.h"
#include "tests/device_variants.h"
#include "tests/half_check.h"
#include "tests/reference_ops.h"
#include "tests/reference_points.h"
#include "tests/vk_test.h"

namespace vkpose::test {
namespace {

// The read paths an fp16 operand can take: texel views (R16F/RGBA16F) and storage buffers.
std::vector<DeviceVariant> read_paths() { return {{"texel", [](DeviceCaps&) {}}, storage_reads()}; }

Tensor half_constant(Graph& g, const std::string& name, const Shape& shape, const std::vector<float>& v) {
  const std::vector<uint16_t> h = to_half(v);
  return g.constant(name, {DType::F16, shape}, h.data());
}

// float_to_half against the nearest half found by search (ties to the even one), and back.
TEST(HalfConversion, RoundsToNearestEven) {
  for (uint32_t h = 0; h < 65536; ++h) {
    const float f = half_to_float(uint16_t(h));
    if (std::isnan(f)) continue;
    EXPECT_EQ(float_to_half(f), h) << h;
  }
  const std::vector<float> v = random_floats(20000, 41, -70000.f, 70000.f), small = random_floats(20000, 42, -1e-4f, 1e-4f);
  for (const std::vector<float>* set : {&v, &small})
    for (float f : *set) {
      const uint16_t h = float_to_half(f);
      const double got = half_to_float(h);
      if (std::isinf(got)) {
        EXPECT_GE(std::abs(f), 65520.f) << f;  // past the largest half plus half an ulp
        continue;
      }
      for (const uint16_t n : {uint16_t(h - 1), uint16_t(h + 1)}) {
        if ((n ^ h) & 0x8000) continue;  // across zero
        const double other = half_to_float(n);
        if (std::isinf(other) || std::isnan(other)) continue;
        const double e = std::abs(got - f), e_other = std::abs(other - f);
        EXPECT_TRUE(e < e_other || (e == e_other && !(h & 1))) << f << " -> " << got << ", " << other << " is nearer";
      }
    }
}

TEST(KernelVariants, Fp16OperandsPickTheF16ModuleAndTheirTexelFormats) {
  EXPECT_EQ(kernel_variant("gemm", ReadPath::Storage, true, true), "gemm.ssbo.f16");
  EXPECT_EQ(kernel_pipeline("gemm", ReadPath::Texel, {}, 0, {64}, 0).shader, "gemm");
  const PipelineDesc d = kernel_pipeline("gemm", ReadPath::Texel, {}, 0, {64}, f16_bindings({{0, DType::F16}, {5, DType::F32}, {7, DType::F16}}));
  EXPECT_EQ(d.shader, "gemm.f16");
  EXPECT_EQ(d.f16_bindings, (1u << 0) | (1u << 7));
  EXPECT_EQ(float_texel_format(DType::F16, 4), VK_FORMAT_R16G16B16A16_SFLOAT);
  EXPECT_EQ(float_texel_format(DType::F32, 1), VK_FORMAT_R32_SFLOAT);
  DeviceCaps c;
  c.uniform_texel_formats = true, c.max_texel_buffer_elements = 1u << 27;
  const BufferRegion r{VK_NULL_HANDLE, 0, 4096};
  EXPECT_EQ(choose_read_path(c, {float_operand(r, DType::F16, 4)}), ReadPath::Storage);  // no fp16 texel formats
  c.uniform_texel_formats_f16 = true;
  EXPECT_EQ(choose_read_path(c, {float_operand(r, DType::F16, 4)}), ReadPath::Texel);
}

class Fp16Storage : public VkTest {
 protected:
  void SetUp() override {
    VkTest::SetUp();
    if (!ctx().caps().storage_buffer_16bit) GTEST_SKIP() << "no storageBuffer16BitAccess on " << ctx().caps().name;
  }
};

std::vector<double> scaled(const std::vector<double>& abs_sum, double rel) {
  std::vector<double> s(abs_sum.size());
  for (size_t i = 0; i < s.size(); ++i) s[i] = rel * abs_sum[i];
  return s;
}

TEST_F(Fp16Storage, GemmAndConvolutions) {
  const int64_t M = 97, N = 61, K = 131, H = 13, W = 17, cin = 8, cout = 12;
  const auto a = round_to_half(random_floats(size_t(M * K), 1)), b = round_to_half(random_floats(size_t(K * N), 2));
  const auto bias = random_floats(size_t(N), 3), res = round_to_half(random_floats(size_t(M * N), 6));
  const auto x = round_to_half(random_floats(size_t(H * W * cin), 4)), w = round_to_half(random_floats(size_t(9 * cin * cout), 5));
  std::vector<double> mm_sum, conv_sum;
  auto mm_want = ref_matmul(a, b, &bias, M, N, K, &mm_sum);
  for (size_t i = 0; i < mm_want.size(); ++i) mm_want[i] = ref_gelu(mm_want[i]) + res[i];
  int64_t oh, ow;
  const auto conv_want = ref_conv2d(x, w, nullptr, H, W, cin, 3, 3, cout, 1, 1, 1, &oh, &ow, &conv_sum);
  for (const DeviceVariant& v : read_paths()) {
    ScopedCaps caps(ctx(), v.narrow);
    for (const DType storage : {DType::F16, DType::F32}) {
      Graph g(ctx(), "fp16 gemm " + v.name);
      Tensor ta = g.input("a", {DType::F16, {M, K}}), tx = g.input("x", {DType::F16, {H, W, cin}});
      Tensor tr = g.input("r", {DType::F16, {M, N}});
      g.set_float_storage(storage);
      g.output("mm", ops::matmul(g, ta, half_constant(g, "b", {K, N}, b), g.constant("bias", {N}, bias),
                                 {Activation::Gelu}, "", tr));
      g.output("conv", ops::conv2d(g, tx, half_constant(g, "w", {3, 3, cin, cout}, w), {}, ConvParams::same(1, 1)));
      auto prog = g.compile();
      EXPECT_EQ(prog->output_desc("mm").dtype, storage);
      prog->write_input("a", to_half(a));
      prog->write_input("x", to_half(x));
      prog->write_input("r", to_half(res));
      prog->run();
      if (storage == DType::F32) {
        // fp16 operands read into fp32 results: exactly the fp32 kernel's accuracy.
        expect_near_all(prog->output_f32("mm"), mm_want, 1e-5, 1e-5, "matmul f16 in, f32 out " + v.name);
        continue;
      }
      const auto mm_slack = scaled(mm_sum, 4e-6), conv_slack = scaled(conv_sum, 4e-6);
      expect_half_close(prog->output_f32("mm"), mm_want, mm_slack, "matmul " + v.name);
      expect_half_close(prog->output_f32("conv"), conv_want, conv_slack, "conv2d " + v.name);
      expect_bound_catches_truncation(mm_want, mm_slack, "matmul");
      expect_bound_catches_truncation(conv_want, conv_slack, "conv2d");
      std::vector<float> mm_f32(mm_want.begin(), mm_want.end());
      expect_differs_from_f32(prog->output_f32("mm"), mm_f32, "matmul " + v.name);
    }
  }
}

// One graph of every other network op with fp16 inputs and fp16 outputs, each against its
// reference on the rounded inputs. Slack per op: the fp32 arithmetic's own error (as the fp32 op
// tests allow), so the bound is the output's fp16 rounding plus that.
TEST_F(Fp16Storage, NormsAttentionResamplingAndPointOps) {
  const int64_t rows = 301, k = 5, m = 411, c = 36, h = 9, w = 12, heads = 2, ws = 7, shift = 3, C = 16;
  const int64_t span = 2 * ws - 1;
  const auto x = round_to_half(random_floats(size_t(rows * c), 11)), y = round_to_half(random_floats(size_t(rows * c), 19));
  const auto gm = random_floats(size_t(c), 12), bt = random_floats(size_t(c), 13);
  const auto s = round_to_half(random_floats(size_t(rows * k * c), 14, -3.f, 3.f)), xk = round_to_half(random_floats(size_t(rows * k * c), 15));
  const auto idx = random_indices(size_t(rows * k), int32_t(m), 16);
  const auto src = round_to_half(random_floats(size_t(m * c), 17)), xyz = random_floats(size_t(m * 3), 18);
  const auto img = round_to_half(random_floats(size_t(h * w * c), 20));
  const auto qkv = round_to_half(random_floats(size_t(h * w * 3 * C), 21)), qkv_pad = random_floats(size_t(3 * C), 22);
  const auto table = random_floats(size_t(span * span * heads), 23, -2.f, 2.f);
  const std::vector<int32_t> pixels = random_indices(97, int32_t(2 * h * 2 * w), 24);

  std::vector<double> add_want(x.size()), gelu_want(x.size());
  for (size_t i = 0; i < x.size(); ++i) add_want[i] = double(x[i]) + y[i], gelu_want[i] = ref_gelu(x[i]);
  const std::vector<double> qkv_d(qkv.begin(), qkv.end());
  const auto attention_want = ref_window_attention(qkv_d, qkv_pad, table, int(h), int(w), int(C), int(heads), int(ws),
                                                   int(shift), -100.0);
  const auto resize_want = ref_resize(img, int(h), int(w), int(c), int(2 * h), int(2 * w));
  std::vector<double> sample_want;
  for (int32_t p : pixels)
    for (int64_t j = 0; j < c; ++j) sample_want.push_back(resize_want[size_t(p) * c + j]);
  const struct {
    const char* name;
    std::vector<double> want;
    double slack;
  } cases[] = {
      {"add", add_want, 0},
      {"gelu", gelu_want, 1e-6},
      {"layer_norm", ref_layer_norm(x, gm, bt, rows, c, 1e-5), 1e-5},
      {"softmax", ref_softmax(x, rows, c), 1e-7},
      {"softmax_pool", ref_softmax_pool(xk, s, rows, k, c), 1e-6},
      {"gather_max", ref_gather_max(src, c, idx, rows, k), 0},
      {"relative_position", ref_relative_position(xyz, idx, rows, k), 1e-6},
      {"window_attention", attention_want, 2e-5},
      {"resize", resize_want, 1e-6},
      {"sample_at_pixels", sample_want, 1e-6},
  };
  for (const DeviceVariant& v : read_paths()) {
    ScopedCaps narrowed(ctx(), v.narrow);
    Graph g(ctx(), "fp16 ops " + v.name);
    Tensor tx = g.input("x", {DType::F16, {rows, c}}), ty = g.input("y", {DType::F16, {rows, c}});
    Tensor ti = g.input("idx", {DType::I32, {rows, k}});
    Tensor timg = g.input("img", {DType::F16, {h, w, c}}), tqkv = g.input("qkv", {DType::F16, {h, w, 3 * C}});
    g.set_float_storage(DType::F16);
    g.output("add", ops::add(g, tx, ty));
    g.output("gelu", ops::activate(g, tx, {Activation::Gelu}));
    g.output("layer_norm", ops::layer_norm(g, tx, g.constant("g", {c}, gm), g.constant("b", {c}, bt)));
    g.output("softmax", ops::softmax(g, tx));
    g.output("softmax_pool", ops::softmax_pool(g, half_constant(g, "xk", {rows, k, c}, xk), half_constant(g, "s", {rows, k, c}, s)));
    g.output("gather_max", ops::gather_max(g, half_constant(g, "src", {m, c}, src), ti));
    g.output("relative_position", ops::relative_position(g, g.constant("xyz", {m, 3}, xyz), ti));
    g.output("window_attention",
             g.add1(std::make_unique<WindowAttention>(WindowAttentionParams{int(heads), int(ws), int(shift), -100.f}),
                    {tqkv, g.constant("qkv_pad", {3 * C}, qkv_pad), g.constant("table", {span * span, heads}, table)}));
    g.output("resize", ops::resize_bilinear(g, timg, 2 * h, 2 * w));
    g.output("sample_at_pixels", ops::sample_at_pixels(g, timg, g.constant("pixels", {DType::I32, {97}}, pixels.data()), 2 * h, 2 * w));
    auto prog = g.compile();
    prog->write_input("x", to_half(x));
    prog->write_input("y", to_half(y));
    prog->write_input("idx", idx);
    prog->write_input("img", to_half(img));
    prog->write_input("qkv", to_half(qkv));
    prog->run();
    for (const auto& cs : cases) {
      EXPECT_EQ(prog->output_desc(cs.name).dtype, DType::F16) << cs.name;
      const std::vector<float> got = prog->output_f32(cs.name);
      expect_half_close(got, cs.want, cs.slack, std::string(cs.name) + " " + v.name);
      if (std::string(cs.name) == "gather_max") continue;  // copies fp16 values: exact, as in fp32
      expect_bound_catches_truncation(cs.want, std::vector<double>(cs.want.size(), cs.slack), cs.name);
      expect_differs_from_f32(got, std::vector<float>(cs.want.begin(), cs.want.end()), std::string(cs.name) + " " + v.name);
    }
  }
}

// PatchMerging's gather, adaptive pooling and Winograd: fp16 in and out. Winograd's transformed
// tiles and weights stay f32 (engine/ops/winograd.cpp).
TEST_F(Fp16Storage, PatchMergePoolingAndWinograd) {
  const int64_t h = 13, w = 17, cin = 8, cout = 12;
  const auto x = round_to_half(random_floats(size_t(h * w * cin), 31));
  const auto wt = round_to_half(random_floats(size_t(9 * cin * cout), 32));
  std::vector<double> conv_sum;
  int64_t oh, ow;
  const auto conv_want = ref_conv2d(x, wt, nullptr, h, w, cin, 3, 3, cout, 1, 1, 1, &oh, &ow, &conv_sum);
  const int64_t s = 3;
  const std::vector<double> merge_want = ref_patch_merge(x, int(h), int(w), int(cin));
  const std::vector<double> pool_want = ref_adaptive_avg_pool(x, int(h), int(w), int(cin), int(s), int(s));
  // Winograd's transforms add rounding of their own (the fp32 test allows 2e-5 of sum |a b|).
  const auto wino_slack = scaled(conv_sum, 2e-5);
  for (const DeviceVariant& v : read_paths()) {
    ScopedCaps narrowed(ctx(), v.narrow);
    Graph g(ctx(), "fp16 image ops " + v.name);
    Tensor tx = g.input("x", {DType::F16, {h, w, cin}});
    g.set_float_storage(DType::F16);
    g.output("patch_merge", ops::patch_merge(g, tx));
    g.output("pool", ops::adaptive_avg_pool(g, tx, s, s));
    g.output("winograd", ops::conv3x3_winograd(g, tx, wt, {}, {}, "winograd"));
    auto prog = g.compile();
    prog->write_input("x", to_half(x));
    prog->run();
    EXPECT_EQ(prog->output_desc("winograd").dtype, DType::F16);
    expect_half_close(prog->output_f32("patch_merge"), merge_want, 0, "patch_merge " + v.name);  // exact: a copy
    expect_half_close(prog->output_f32("pool"), pool_want, 1e-6, "adaptive_avg_pool " + v.name);
    expect_half_close(prog->output_f32("winograd"), conv_want, wino_slack, "winograd " + v.name);
    expect_bound_catches_truncation(pool_want, std::vector<double>(pool_want.size(), 1e-6), "adaptive_avg_pool");
    expect_differs_from_f32(prog->output_f32("pool"), std::vector<float>(pool_want.begin(), pool_want.end()), "pool " + v.name);
  }
}

}  // namespace
}  // namespace vkpose::test
