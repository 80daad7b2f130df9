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

void record_gemm(RecordContext& ctx, const ImplicitGemm& g, const Epilogue& ep, bool has_bias) {
  const GemmTiling t = GemmTiling::for_device(ctx.context.caps());
  // The kernel indexes with 32-bit integers.
  for (size_t i = 0; i < ctx.in.size(); ++i)
    if (ctx.in_desc[i].numel() >= (int64_t(1) << 31)) throw Error("tensor too large for 32-bit indexing");
  const bool vec_a = g.cin % 4 == 0;
  const bool vec_bc = g.N % 4 == 0;
  PipelineDesc desc{"gemm",
                    {BindingType::UniformTexel, BindingType::UniformTexel, BindingType::UniformTexel,
                     BindingType::UniformTexel, BindingType::Storage, BindingType::Storage, BindingType::Storage},
                    sizeof(GemmPush),
                    {t.local, t.tm, t.tn4, t.xc, t.unroll, vec_a, vec_bc, vec_bc, has_bias, int(ep.act)}};
  const Pipeline& pipe = ctx.pipeline(desc);
  const BufferRegion& a = ctx.in[0];
  const BufferRegion& b = ctx.in[1];
  const BufferRegion bias = has_bias ? ctx.in[2] : ctx.out[0];  // bound but unread without bias
  const BufferRegion c = ctx.out[0].padded(16);
  std::vector<Binding> bindings = {
      {a, Access::Read, BindingType::UniformTexel, VK_FORMAT_R32G32B32A32_SFLOAT},
      {a, Access::Read, BindingType::UniformTexel, VK_FORMAT_R32_SFLOAT},
      {b, Access::Read, BindingType::UniformTexel, VK_FORMAT_R32G32B32A32_SFLOAT},
      {b, Access::Read, BindingType::UniformTexel, VK_FORMAT_R32_SFLOAT},
      {bias, Access::Read, BindingType::Storage},
      {c, Access::Write, BindingType::Storage},
      {c, Access::Write, BindingType::Storage},
  };
  GemmPush push{int32_t(g.M), int32_t(g.N), int32_t(g.K), int32_t(g.cin), int32_t(g.h), int32_t(g.w), int32_t(g.ow),
                int32_t(g.kh), int32_t(g.kw), int32_t(g.stride), int32_t(g.pad), int32_t(g.cin), 0, int32_t(g.N),
                int32_t(g.N), 0, ep.alpha};
  const int64_t tile_rows = int64_t(t.local / t.xc) * t.tm, tile_cols = int64_t(t.xc) * t.tn4 * 4;
  ctx.dispatch(pipe, bindings, push, {div_up(g.N, tile_cols), div_up(g.M, tile_rows), 1}, 2.0 * g.M * g.N * g.K);
}

void check_bias(const std::string& op, const std::vector<TensorDesc>& in, int64_t n) {
  if (in.size() == 3) {
    expect_dtype(op, in, 2, DType::F32);
    if (in[2].rank() != 1 || in[2].dim(0) != n)
      shape_error(op, "bias must be [" + std::to_string(n) + "]", in);
  }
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
  if (in.size() != 2 && in.size() != 3) shape_error(kind(), "expects inputs {A, B} or {A, B, bias}", in);
  expect_dtype(kind(), in, 0, DType::F32);
  expect_dtype(kind(), in, 1, DType::F32);
  if (in[0].rank() < 2 || in[1].rank() != 2) shape_error(kind(), "A must have rank >= 2 and B rank 2", in);
  if (in[0].dim(-1) != in[1].dim(0))
    shape_error(kind(), "inner dimensions differ: A has K=" + std::to_string(in[0].dim(-1)) + ", B has K=" +
                            std::to_string(in[1].dim(0)), in);
  check_bias(kind(), in, in[1].dim(1));
  Shape out = in[0].shape;
  out.back() = in[1].dim(1);
  return {{DType::F32, out}};
}

void MatMul::record(RecordContext& ctx) const {
  const int64_t K = ctx.in_desc[0].dim(-1), N = ctx.in_desc[1].dim(1), M = ctx.in_desc[0].numel() / K;
  record_gemm(ctx, {M, N, K, K, M, 1, 1, 1, 1, 1, 0}, epilogue_, ctx.in.size() == 3);
}

std::string Conv2d::kind() const { return "conv2d"; }

std::vector<TensorDesc> Conv2d::infer(const std::vector<TensorDesc>& in) const {
  if (in.size() != 2 && in.size() != 3) shape_error(kind(), "expects inputs {x, w} or {x, w, bias}", in);
  expect_dtype(kind(), in, 0, DType::F32);
  expect_dtype(kind(), in, 1, DType::F32);
  if (in[0].rank() != 3 || in[1].rank() != 4) shape_error(kind(), "x must be [H,W,Cin] and w [KH,KW,Cin,Cout]", in);
  if (in[0].dim(2) != in[1].dim(2))
    shape_error(kind(), "x has " + std::to_string(in[0].dim(2)) + " channels, w expects " + std::to_string(in[1].dim(2)), in);
  if (params_.stride < 1 || params_.pad < 0) shape_error(kind(), "stride must be >= 1 and pad >= 0", in);
  const int64_t oh = (in[0].dim(0) + 2 * params_.pad - in[1].dim(0)) / params_.stride + 1;
  const int64_t ow = (in[0].dim(1) + 2 * params_.pad - in[1].dim(1)) / params_.stride + 1;
  if (oh <= 0 || ow <= 0) shape_error(kind(), "kernel larger than the padded input", in);
  check_bias(kind(), in, in[1].dim(3));
  return {{DType::F32, {oh, ow, in[1].dim(3)}}};
}

void Conv2d::record(RecordContext& ctx) const {
  const TensorDesc &x = ctx.in_desc[0], &w = ctx.in_desc[1], &y = ctx.out_desc[0];
  ImplicitGemm g{y.dim(0) * y.dim(1), w.dim(3), w.dim(0) * w.dim(1) * w.dim(2), x.dim(2), x.dim(0), x.dim(1),
                 y.dim(1), w.dim(0), w.dim(1), params_.stride, params_.pad};
  ctx.kind = "conv2d_" + std::to_string(w.dim(0)) + "x" + std::to_string(w.dim(1));
  record_gemm(ctx, g, epilogue_, ctx.in.size() == 3);
}

}  // namespace vkpose
