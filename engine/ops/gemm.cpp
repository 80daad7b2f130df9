#include "engine/ops/gemm.h"

#include <cstdio>
#include <cstdlib>

#include "engine/device.h"
#include "engine/error.h"

namespace vkpose {
namespace {

struct GemmPush {
  int32_t M, N, K;
  int32_t cin;
  int32_t h, w, ow;
  int32_t kh, kw, stride, pad;
  int32_t a_stride, a_offset;
  int32_t ldb;
  int32_t ldc, c_offset;
  float alpha;
};
static_assert(sizeof(GemmPush) <= 128, "GemmPush must match shaders/gemm.comp and fit 128 bytes");

// The problem as the kernel sees it: C[M, N] = im2col(image)[M, K] * B[K, N].
struct ImplicitGemm {
  int64_t M, N, K, cin, h, w, ow, kh, kw, stride, pad;
};

// Inputs: ctx.in = {A, B, [bias], [residual]}.
void record_gemm(RecordContext& ctx, const ImplicitGemm& g, const Epilogue& ep, bool has_bias, bool has_residual) {
  const GemmTiling t = GemmTiling::for_device(ctx.context.caps());
  // The kernel indexes with 32-bit integers.
  for (size_t i = 0; i < ctx.in.size(); ++i)
    if (ctx.in_desc[i].numel() >= (int64_t(1) << 31)) throw Error("tensor too large for 32-bit indexing");
  const bool vec_a = g.cin % 4 == 0;
  const bool vec_bc = g.N % 4 == 0;
  PipelineDesc desc{"gemm",
                    {BindingType::UniformTexel, BindingType::UniformTexel, BindingType::UniformTexel,
                     BindingType::UniformTexel, BindingType::Storage, BindingType::Storage, BindingType::Storage,
                     BindingType::Storage},
                    sizeof(GemmPush),
                    {t.local, t.tm, t.tn4, t.xc, t.unroll, vec_a, vec_bc, vec_bc, has_bias, int(ep.act), has_residual}};
  const Pipeline& pipe = ctx.pipeline(desc);
  const BufferRegion& a = ctx.in[0];
  const BufferRegion& b = ctx.in[1];
  // Absent operands are bound to another buffer of the op but never read.
  const BufferRegion bias = has_bias ? ctx.in[2] : ctx.in[1];
  const BufferRegion residual = has_residual ? ctx.in.back() : ctx.in[1];
  const BufferRegion c = ctx.out[0].padded(16);
  std::vector<Binding> bindings = {
      {a, Access::Read, BindingType::UniformTexel, VK_FORMAT_R32G32B32A32_SFLOAT},
      {a, Access::Read, BindingType::UniformTexel, VK_FORMAT_R32_SFLOAT},
      {b, Access::Read, BindingType::UniformTexel, VK_FORMAT_R32G32B32A32_SFLOAT},
      {b, Access::Read, BindingType::UniformTexel, VK_FORMAT_R32_SFLOAT},
      {bias, Access::Read, BindingType::Storage},
      {c, Access::Write, BindingType::Storage},
      {c, Access::Write, BindingType::Storage},
      {residual, Access::Read, BindingType::Storage},
  };
  GemmPush push{int32_t(g.M), int32_t(g.N), int32_t(g.K), int32_t(g.cin), int32_t(g.h), int32_t(g.w), int32_t(g.ow),
                int32_t(g.kh), int32_t(g.kw), int32_t(g.stride), int32_t(g.pad), int32_t(g.cin), 0, int32_t(g.N),
                int32_t(g.N), 0, ep.alpha};
  const int64_t tile_rows = int64_t(t.local / t.xc) * t.tm, tile_cols = int64_t(t.xc) * t.tn4 * 4;
  ctx.dispatch(pipe, bindings, push, {div_up(g.N, tile_cols), div_up(g.M, tile_rows), 1}, 2.0 * g.M * g.N * g.K);
}

// Optional inputs after {A, B}: bias [n] if `has_bias`, then the residual (shape `out`) if
// `has_residual`.
void check_extras(const std::string& op, const std::vector<TensorDesc>& in, bool has_bias, bool has_residual,
                  int64_t n, const Shape& out) {
  if (in.size() != 2 + size_t(has_bias) + size_t(has_residual))
    shape_error(op, std::string("expects inputs {A, B") + (has_bias ? ", bias" : "") + (has_residual ? ", residual" : "") + "}", in);
  if (has_bias) {
    expect_dtype(op, in, 2, DType::F32);
    if (in[2].rank() != 1 || in[2].dim(0) != n) shape_error(op, "bias must be [" + std::to_string(n) + "]", in);
  }
  if (has_residual && !(in.back() == TensorDesc{DType::F32, out}))
    shape_error(op, "residual must be f32" + shape_str(out), in);
}

}  // namespace

const char* activation_name(Activation a) {
  switch (a) {
    case Activation::None: return "none";
    case Activation::Relu: return "relu";
    case Activation::LeakyRelu: return "leaky_relu";
    case Activation::Gelu: return "gelu";
  }
  return "?";
}

GemmTiling GemmTiling::for_device(const DeviceCaps& caps) {
  GemmTiling t;
  if (!caps.quirks.ssbo_loads_slow) t = {8, 2, 16, 128, 1};  // GPUs: more, smaller tiles
  if (const char* env = std::getenv("VKPOSE_GEMM_TILE")) {
    GemmTiling o;
    if (std::sscanf(env, "%dx%dx%dx%dx%d", &o.tm, &o.tn4, &o.xc, &o.local, &o.unroll) != 5 || o.tm <= 0 ||
        o.tn4 <= 0 || o.xc <= 0 || o.local % o.xc || o.unroll <= 0)
      throw Error(std::string("VKPOSE_GEMM_TILE='") + env + "' is not TMxTN4xXCxLOCALxUNROLL with LOCAL % XC == 0");
    t = o;
  }
  return t;
}

std::string GemmTiling::str() const {
  char s[64];
  std::snprintf(s, sizeof s, "TM%d TN4=%d XC%d L%d U%d", tm, tn4, xc, local, unroll);
  return s;
}

std::vector<TensorDesc> MatMul::infer(const std::vector<TensorDesc>& in) const {
  if (in.size() < 2) shape_error(kind(), "expects inputs {A, B, [bias], [residual]}", in);
  expect_dtype(kind(), in, 0, DType::F32);
  expect_dtype(kind(), in, 1, DType::F32);
  if (in[0].rank() < 2 || in[1].rank() != 2) shape_error(kind(), "A must have rank >= 2 and B rank 2", in);
  if (in[0].dim(-1) != in[1].dim(0))
    shape_error(kind(), "inner dimensions differ: A has K=" + std::to_string(in[0].dim(-1)) + ", B has K=" +
                            std::to_string(in[1].dim(0)), in);
  Shape out = in[0].shape;
  out.back() = in[1].dim(1);
  check_extras(kind(), in, has_bias_, has_residual_, in[1].dim(1), out);
  return {{DType::F32, out}};
}

void MatMul::record(RecordContext& ctx) const {
  const int64_t K = ctx.in_desc[0].dim(-1), N = ctx.in_desc[1].dim(1), M = ctx.in_desc[0].numel() / K;
  record_gemm(ctx, {M, N, K, K, M, 1, 1, 1, 1, 1, 0}, epilogue_, has_bias_, has_residual_);
}

std::string Conv2d::kind() const { return "conv2d"; }

std::vector<TensorDesc> Conv2d::infer(const std::vector<TensorDesc>& in) const {
  if (in.size() < 2) shape_error(kind(), "expects inputs {x, w, [bias], [residual]}", in);
  expect_dtype(kind(), in, 0, DType::F32);
  expect_dtype(kind(), in, 1, DType::F32);
  if (in[0].rank() != 3 || in[1].rank() != 4) shape_error(kind(), "x must be [H,W,Cin] and w [KH,KW,Cin,Cout]", in);
  if (in[0].dim(2) != in[1].dim(2))
    shape_error(kind(), "x has " + std::to_string(in[0].dim(2)) + " channels, w expects " + std::to_string(in[1].dim(2)), in);
  if (params_.stride < 1 || params_.pad < 0 || params_.pad_end < 0)
    shape_error(kind(), "stride must be >= 1 and padding >= 0", in);
  const int64_t oh = (in[0].dim(0) + params_.pad + params_.pad_end - in[1].dim(0)) / params_.stride + 1;
  const int64_t ow = (in[0].dim(1) + params_.pad + params_.pad_end - in[1].dim(1)) / params_.stride + 1;
  if (oh <= 0 || ow <= 0) shape_error(kind(), "kernel larger than the padded input", in);
  const Shape out = {oh, ow, in[1].dim(3)};
  check_extras(kind(), in, has_bias_, has_residual_, in[1].dim(3), out);
  return {{DType::F32, out}};
}

void Conv2d::record(RecordContext& ctx) const {
  const TensorDesc &x = ctx.in_desc[0], &w = ctx.in_desc[1], &y = ctx.out_desc[0];
  ImplicitGemm g{y.dim(0) * y.dim(1), w.dim(3), w.dim(0) * w.dim(1) * w.dim(2), x.dim(2), x.dim(0), x.dim(1),
                 y.dim(1), w.dim(0), w.dim(1), params_.stride, params_.pad};
  ctx.kind = "conv2d_" + std::to_string(w.dim(0)) + "x" + std::to_string(w.dim(1));
  record_gemm(ctx, g, epilogue_, has_bias_, has_residual_);
}

}  // namespace vkpose
