#include "engine/ops/gemm.h"

#include "engine/ops/gemm_kernel.h"

#include <cstdio>
#include <cstdlib>

#include "engine/device.h"
#include "engine/error.h"

namespace vkpose {
namespace {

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

// ctx.in = {A, B, [bias], [residual]}
static void bind_operands(RecordContext& ctx, GemmKernel& k, bool has_bias, bool has_residual) {
  k.a = ctx.in[0];
  k.b = ctx.in[1];
  if (has_bias) k.bias = ctx.in[2];
  if (has_residual) k.residual = ctx.in.back();
  k.c = ctx.out[0];
}

void MatMul::record(RecordContext& ctx) const {
  const int64_t K = ctx.in_desc[0].dim(-1), N = ctx.in_desc[1].dim(1), M = ctx.in_desc[0].numel() / K;
  GemmKernel k = GemmKernel::dense(M, N, K);
  k.epilogue = epilogue_;
  bind_operands(ctx, k, has_bias_, has_residual_);
  record_gemm_kernel(ctx, k);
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
  GemmKernel k;
  k.M = y.dim(0) * y.dim(1), k.N = w.dim(3), k.K = w.dim(0) * w.dim(1) * w.dim(2);
  k.cin = x.dim(2), k.h = x.dim(0), k.w = x.dim(1), k.ow = y.dim(1);
  k.kh = w.dim(0), k.kw = w.dim(1), k.stride = params_.stride, k.pad = params_.pad;
  k.epilogue = epilogue_;
  bind_operands(ctx, k, has_bias_, has_residual_);
  ctx.kind = "conv2d_" + std::to_string(w.dim(0)) + "x" + std::to_string(w.dim(1));
  record_gemm_kernel(ctx, k);
}

}  // namespace vkpose
