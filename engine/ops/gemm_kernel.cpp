#include "engine/ops/gemm_kernel.h"

#include <algorithm>

#include "engine/device.h"
#include "core/error.h"
#include "engine/ops/read_path.h"

namespace vkpose {
namespace {

struct GemmPush {
  int32_t M, N, K;
  int32_t cin;
  int32_t h, w, ow;
  int32_t kh, kw, stride_y, stride_x, pad;
  int32_t a_stride, a_offset;
  int32_t ldb;
  int32_t ldc, c_offset;
  int32_t a_batch, b_batch, c_batch;
  float alpha;
  int32_t has_bias, act, has_residual;
};
static_assert(sizeof(GemmPush) <= 128, "GemmPush must match shaders/gemm.comp and fit 128 bytes");

}  // namespace

GemmKernel GemmKernel::dense(int64_t M, int64_t N, int64_t K) {
  GemmKernel k;
  k.M = M, k.N = N, k.K = K, k.cin = K, k.h = M, k.w = 1;
  return k;
}

void record_gemm_kernel(RecordContext& ctx, const GemmKernel& k) {
  const DeviceCaps& caps = ctx.context.caps();
  const GemmShape shape{k.M, k.N, k.K, k.kh * k.kw, k.batch};
  if (auto* log = caps.preferences.problem_log.gemm) {
    GemmKernel geometry = k;
    geometry.a = geometry.b = geometry.c = geometry.bias = geometry.residual = {};
    log->emplace(shape, geometry);
  }
  const GemmTiling t = GemmTiling::for_problem(caps, shape);
  // The kernel indexes with 32-bit integers.
  for (const auto& [r, t] : {std::pair{k.a, k.a_type}, {k.b, k.b_type}, {k.c, k.c_type}})
    if (r.size / dtype_size(t) >= (uint64_t(1) << 31)) throw Error("operand too large for 32-bit indexing");
  const bool has_bias = k.bias.buffer != VK_NULL_HANDLE, has_residual = k.residual.buffer != VK_NULL_HANDLE;
  const int64_t a_stride = k.a_row_stride ? k.a_row_stride : k.cin;
  const bool vec_a = k.cin % 4 == 0 && k.a_batch_stride % 4 == 0 && a_stride % 4 == 0 && k.a_offset % 4 == 0;
  const bool vec_bc = k.N % 4 == 0 && k.b_batch_stride % 4 == 0 && k.c_batch_stride % 4 == 0;
  const int64_t oh = div_up(k.M, k.ow);  // every tap of every output pixel inside the image:
  const bool in_bounds = k.pad == 0 && (oh - 1) * k.stride_y + k.kh <= k.h && (k.ow - 1) * k.stride_x + k.kw <= k.w;
  const bool gelu = k.epilogue.act == Activation::Gelu;  // a specialization: see shaders/gemm.comp
  // Absent operands are bound to the first bytes of B, never read.
  const BufferRegion unused = k.b.sub(0, std::min<VkDeviceSize>(k.b.size, 16));
  const BufferRegion bias = has_bias ? k.bias : unused;
  const BufferRegion residual = has_residual ? k.residual : unused;
  const DType residual_type = has_residual ? k.residual_type : k.b_type;
  const std::vector<ReadOperand> reads = {float_operand(k.a, k.a_type, 4),           float_operand(k.a, k.a_type, 1),
                                          float_operand(k.b, k.b_type, 4),           float_operand(k.b, k.b_type, 1),
                                          float_operand(residual, residual_type, 4), float_operand(residual, residual_type, 1)};
  const auto tuned_reads = caps.preferences.gemm_read_paths.find(shape);
  const ReadPath path = choose_read_path(caps, reads, tuned_reads != caps.preferences.gemm_read_paths.end()
                                                          ? tuned_reads->second : caps.preferences.read_path);
  const BindingType R = read_binding_type(path), S = BindingType::Storage;
  const uint32_t f16 = f16_bindings({{0, k.a_type}, {1, k.a_type}, {2, k.b_type}, {3, k.b_type}, {5, k.c_type},
                                     {6, residual_type}, {7, residual_type}});
  const bool subgroups = has_subgroup_ops(caps, VK_SUBGROUP_FEATURE_BASIC_BIT | VK_SUBGROUP_FEATURE_BALLOT_BIT);
  const Pipeline& pipe = ctx.pipeline(kernel_pipeline(
      "gemm", path, {R, R, R, R, S, S, R, R}, sizeof(GemmPush),
      {t.local, t.tm, t.tn4, t.xc, t.unroll, vec_a, vec_bc, vec_bc, in_bounds, gelu, gemm_broadcast_lanes(caps, t)}, f16,
      subgroups));
  const BufferRegion c = k.c.padded(16);
  std::vector<Binding> bindings = {
      read_binding(path, reads[0]),
      read_binding(path, reads[1]),
      read_binding(path, reads[2]),
      read_binding(path, reads[3]),
      {bias, Access::Read, BindingType::Storage},
      {c, Access::Write, BindingType::Storage},
      read_binding(path, reads[4]),
      read_binding(path, reads[5]),
  };
  GemmPush push{int32_t(k.M),      int32_t(k.N),      int32_t(k.K),           int32_t(k.cin),
                int32_t(k.h),      int32_t(k.w),      int32_t(k.ow),          int32_t(k.kh),
                int32_t(k.kw),     int32_t(k.stride_y), int32_t(k.stride_x),  int32_t(k.pad),
                int32_t(a_stride),
                int32_t(k.a_offset), int32_t(k.N),    int32_t(k.N),           0,
                int32_t(k.a_batch_stride), int32_t(k.b_batch_stride), int32_t(k.c_batch_stride), k.epilogue.alpha,
                has_bias,          int32_t(k.epilogue.act), has_residual};
  ctx.dispatch(pipe, bindings, push, {div_up(k.N, t.cols()), div_up(k.M, t.rows()), uint32_t(k.batch)},
               k.reported_flops >= 0 ? k.reported_flops : k.flops());
}

}  // namespace vkpose
