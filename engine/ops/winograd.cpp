#include "engine/ops/winograd.h"

#include <algorithm>
#include <memory>

#include "engine/device.h"
#include "engine/error.h"
#include "engine/ops/gemm_kernel.h"
#include "engine/ops/grid.h"
#include "engine/ops/read_path.h"

namespace vkpose {
namespace {
constexpr int kLocal = 64;
constexpr int64_t kTile = 4, kPositions = 36;
// Workspace per band of tile rows (within maxStorageBufferRange): 16 MiB keeps the transformed
// band small against the activation peak (UPerHead's fused bottleneck at 480x640 set it with 64 MiB)
// and measured no slower on lavapipe than 64 MiB.
constexpr uint64_t kBandBytes = 16ull << 20;

struct TransformPush {
  int32_t h, w, c4, tiles_x, tile_row0, band_tiles;
  float alpha;
};

int64_t tiles(int64_t n) { return (n + kTile - 1) / kTile; }

// Tile rows per band: as many as fit the workspace budget (and the device's binding range).
int64_t band_rows(const std::vector<TensorDesc>& in, uint64_t max_range) {
  const int64_t tx = tiles(in[0].dim(1)), c = std::max(in[0].dim(2), in[1].dim(2));
  const uint64_t per_row = uint64_t(kPositions * tx * c * 4);
  const uint64_t budget = std::min<uint64_t>(kBandBytes, max_range);
  return std::clamp<int64_t>(int64_t(budget / per_row), 1, tiles(in[0].dim(0)));
}
}  // namespace

void winograd_f43_weights(const float* w, int64_t cin, int64_t cout, float* u) {
  static const double G[6][3] = {{1.0 / 4, 0, 0},
                                 {-1.0 / 6, -1.0 / 6, -1.0 / 6},
                                 {-1.0 / 6, 1.0 / 6, -1.0 / 6},
                                 {1.0 / 24, 1.0 / 12, 1.0 / 6},
                                 {1.0 / 24, -1.0 / 12, 1.0 / 6},
                                 {0, 0, 1}};
  // One input channel at a time, every output channel in the innermost loop (contiguous in w
  // and u, so the loops vectorise); each element's arithmetic is G g G^T in the same order.
  std::vector<double> gg(size_t(18 * cout));  // (G g)[i][kx] for every co
  for (int64_t ci = 0; ci < cin; ++ci) {
    const float* g[3][3];
    for (int ky = 0; ky < 3; ++ky)
      for (int kx = 0; kx < 3; ++kx) g[ky][kx] = w + ((ky * 3 + kx) * cin + ci) * cout;
    for (int i = 0; i < 6; ++i)
      for (int kx = 0; kx < 3; ++kx) {
        double* row = &gg[size_t((i * 3 + kx) * cout)];
        for (int64_t co = 0; co < cout; ++co)
          row[co] = G[i][0] * double(g[0][kx][co]) + G[i][1] * double(g[1][kx][co]) + G[i][2] * double(g[2][kx][co]);
      }
    for (int i = 0; i < 6; ++i) {
      const double *r0 = &gg[size_t(i * 3 * cout)], *r1 = r0 + cout, *r2 = r1 + cout;
      for (int j = 0; j < 6; ++j) {
        float* out = u + ((i * 6 + j) * cin + ci) * cout;
        for (int64_t co = 0; co < cout; ++co) out[co] = float(r0[co] * G[j][0] + r1[co] * G[j][1] + r2[co] * G[j][2]);
      }
    }
  }
}

std::vector<TensorDesc> Conv3x3Winograd::infer(const std::vector<TensorDesc>& in) const {
  if (in.size() != 2 + size_t(has_bias_) + size_t(has_residual_))
    shape_error(kind(), "expects {x, transformed weights, [bias], [residual]}", in);
  for (size_t i = 0; i < in.size(); ++i) expect_float(kind(), in, i);
  if (has_bias_) expect_dtype(kind(), in, 2, DType::F32);
  if (in[0].rank() != 3 || in[1].rank() != 3 || in[1].dim(0) != kPositions || in[1].dim(1) != in[0].dim(2))
    shape_error(kind(), "x must be [H, W, Cin] and the weights [36, Cin, Cout]", in);
  const int64_t cout = in[1].dim(2);
  if (in[0].dim(2) % 4 || cout % 4) shape_error(kind(), "Cin and Cout must be multiples of 4", in);
  const TensorDesc out{DType::F32, {in[0].dim(0), in[0].dim(1), cout}};
  if (has_bias_ && in[2].shape != Shape{cout}) shape_error(kind(), "bias must be [Cout]", in);
  if (has_residual_ && in.back().shape != out.shape) shape_error(kind(), "residual must be " + out.str(), in);
  return {out};
}

std::vector<TensorDesc> Conv3x3Winograd::scratch(const std::vector<TensorDesc>& in) const {
  // Sized for the largest band; maxStorageBufferRange is at least 128 MiB on every device we
  // target, the band budget is 64 MiB.
  const int64_t band_tiles = band_rows(in, 128ull << 20) * tiles(in[0].dim(1));
  return {{DType::F32, {kPositions, band_tiles, in[0].dim(2)}}, {DType::F32, {kPositions, band_tiles, in[1].dim(2)}}};
}

void Conv3x3Winograd::record(RecordContext& ctx) const {
  const TensorDesc &x = ctx.in_desc[0], &u = ctx.in_desc[1];
  const int64_t H = x.dim(0), W = x.dim(1), cin = x.dim(2), cout = u.dim(2);
  const int64_t tx = tiles(W), ty = tiles(H);
  const int64_t rows = ctx.scratch_desc[0].dim(1) / tx;
  const BufferRegion unused = ctx.in[1].sub(0, 16);  // bound for absent operands, never read
  const BufferRegion bias = has_bias_ ? ctx.in[2] : unused;
  const BufferRegion residual = has_residual_ ? ctx.in.back() : unused;
  const DeviceCaps& caps = ctx.context.caps();
  // The transformed tiles and their products (scratch) stay f32 whatever the storage: the
  // output transform sums 36 of them with coefficients up to 8, which fp16 rounding would amplify.
  const DType x_type = x.dtype, y_type = ctx.out_desc[0].dtype;
  const ReadOperand image = float_operand(ctx.in[0], x_type, 4), products{ctx.scratch[1], VK_FORMAT_R32G32B32A32_SFLOAT};
  const ReadPath in_path = choose_read_path(caps, {image}), out_path = choose_read_path(caps, {products});
  const BindingType S = BindingType::Storage;
  const Pipeline& input = ctx.pipeline(kernel_pipeline("winograd_input", in_path, {read_binding_type(in_path), S},
                                                       sizeof(TransformPush), {kLocal}, f16_bindings({{0, x_type}})));
  const uint32_t out_f16 = f16_bindings({{2, has_residual_ ? ctx.in_desc.back().dtype : DType::F32}, {3, y_type}});
  const Pipeline& output = ctx.pipeline(kernel_pipeline("winograd_output", out_path,
                                                        {read_binding_type(out_path), S, S, S}, sizeof(TransformPush),
                                                        {kLocal, int(e_.act), has_residual_, has_bias_}, out_f16));
  // All three kernels count under this op; the GEMM reports the direct convolution's FLOPs,
  // so the profile's GFLOP/s is the effective rate.
  for (int64_t row0 = 0; row0 < ty; row0 += rows) {
    const int64_t bt = std::min(rows, ty - row0) * tx;
    const BufferRegion v = ctx.scratch[0].sub(0, uint64_t(kPositions * bt * cin * 4));
    const BufferRegion m = ctx.scratch[1].sub(0, uint64_t(kPositions * bt * cout * 4));
    TransformPush in_push{int32_t(H), int32_t(W), int32_t(cin / 4), int32_t(tx), int32_t(row0), int32_t(bt), 0.f};
    ctx.dispatch(input, {read_binding(in_path, image), {v, Access::Write}}, in_push, grid_1d(caps, bt * cin / 4, kLocal), 0);
    GemmKernel k = GemmKernel::dense(bt, cout, cin);
    k.batch = kPositions, k.a_batch_stride = bt * cin, k.b_batch_stride = cin * cout, k.c_batch_stride = bt * cout;
    k.a = v, k.b = ctx.in[1], k.c = m;
    k.b_type = u.dtype;
    k.reported_flops = 2.0 * 9 * double(std::min(rows * kTile, H - row0 * kTile)) * double(W) * double(cin * cout);
    record_gemm_kernel(ctx, k);
    TransformPush out_push{int32_t(H), int32_t(W), int32_t(cout / 4), int32_t(tx), int32_t(row0), int32_t(bt), e_.alpha};
    ctx.dispatch(output,
                 {read_binding(out_path, {m, VK_FORMAT_R32G32B32A32_SFLOAT}), {bias.padded(16)}, {residual.padded(16)},
                  {ctx.out[0], Access::Write}},
                 out_push, grid_1d(caps, bt * cout / 4, kLocal), 0);
  }
}

std::vector<bool> conv3x3_winograd_candidates() { return {true, false}; }

namespace ops {
Tensor conv3x3_winograd(Graph& g, Tensor x, std::vector<float> weights, Tensor bias, Epilogue e,
                        const std::string& name, Tensor residual) {
  const TensorDesc& xd = g.desc(x);
  const int64_t cin = xd.dim(-1), cout = cin > 0 ? int64_t(weights.size()) / (9 * cin) : 0;
  if (int64_t(weights.size()) != 9 * cin * cout || cout == 0)
    throw Error("conv2d_3x3_winograd '" + name + "': " + std::to_string(weights.size()) + " weights for " +
                std::to_string(cin) + " input channels (expected 9 x Cin x Cout)");
  const KernelPreferences& k = g.context().caps().preferences;
  const Conv3x3Shape shape{xd.rank() == 3 ? xd.dim(0) : 0, xd.rank() == 3 ? xd.dim(1) : 0, cin, cout};
  if (k.problem_log.conv3x3 && xd.rank() == 3) k.problem_log.conv3x3->emplace(shape, Conv3x3Problem{xd, e});
  if (auto tuned = k.conv3x3_winograd.find(shape); tuned != k.conv3x3_winograd.end() && !tuned->second) {
    std::vector<Tensor> in = {x, g.constant(name + " weights", {3, 3, cin, cout}, std::move(weights))};
    if (bias.valid()) in.push_back(bias);
    if (residual.valid()) in.push_back(residual);
    return g.add1(std::make_unique<Conv2d>(ConvParams::same(1, 1), e, bias.valid(), residual.valid()), in, name);
  }
  // The transformed weights stay f32 in any float storage: rounded to fp16, the output transform
  // (coefficients up to 8 over 36 products) amplified their error to 1.5 % of the result, 4x the
  // output's own fp16 rounding (tests/test_fp16_storage.cpp).
  Tensor u = g.constant(name + " winograd weights", {DType::F32, {kPositions, cin, cout}},
                        [w = std::make_shared<const std::vector<float>>(std::move(weights)), cin, cout](void* dst) {
                          winograd_f43_weights(w->data(), cin, cout, static_cast<float*>(dst));
                        });
  std::vector<Tensor> in = {x, u};
  if (bias.valid()) in.push_back(bias);
  if (residual.valid()) in.push_back(residual);
  return g.add1(std::make_unique<Conv3x3Winograd>(e, bias.valid(), residual.valid()), in, name);
}
}  // namespace ops

}  // namespace vkpose
