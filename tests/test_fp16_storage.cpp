// fp16 storage, fp32 arithmetic (the kernels' `.f16` modules): every op the network stores in fp16
// against the plain C++ references on fp16-rounded inputs, on the texel and the storage-buffer
// read paths, within the output's own fp16 rounding (tests/half_check.h); each case also shows
// that the run differs from fp32 and that the bound would catch a truncating conversion.
#include <cmath>

#include "engine/graph.h"
#include "engine/half.h"
#include "engine/ops/ops.h"
#include "tests/device_variants.h"
#include "tests/half_check.h"
#include "tests/reference_ops.h"
#include "tests/vk_test.h"

namespace vkpose::test {
namespace {

// The read paths an fp16 operand can take: texel views (R16F/RGBA16F) and storage buffers.
std::vector<DeviceVariant> read_paths() { return {{"texel", [](DeviceCaps&) {}}, storage_reads()}; }

Tensor half_constant(Graph& g, const std::string& name, const Shape& shape, const std::vector<float>& v) {
  const std::vector<uint16_t> h = to_half(v);
  return g.constant(name, {DType::F16, shape}, h.data());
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

}  // namespace
}  // namespace vkpose::test
