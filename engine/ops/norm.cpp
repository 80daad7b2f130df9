#include "engine/ops/norm.h"

namespace vkpose {
namespace {
constexpr int kLocal = 64;

struct LayerNormPush {
  int32_t rows, channels, in_stride, out_stride;
  float eps;
};
struct SoftmaxPush {
  int32_t rows, channels;
};
}  // namespace

std::vector<TensorDesc> LayerNorm::infer(const std::vector<TensorDesc>& in) const {
  expect_inputs(kind(), in, 3);
  for (size_t i = 0; i < 3; ++i) expect_dtype(kind(), in, i, DType::F32);
  const int64_t c = in[0].dim(-1);
  if (in[1].shape != Shape{c} || in[2].shape != Shape{c})
    shape_error(kind(), "gamma and beta must be [" + std::to_string(c) + "]", in);
  return {in[0]};
}

void LayerNorm::record(RecordContext& ctx) const {
  const int64_t c = ctx.in_desc[0].dim(-1), rows = ctx.in_desc[0].numel() / c;
  const Pipeline& pipe = ctx.pipeline({"layernorm",
                                       {BindingType::Storage, BindingType::Storage, BindingType::Storage, BindingType::Storage},
                                       sizeof(LayerNormPush),
                                       {kLocal}});
  std::vector<Binding> b = {{ctx.in[0]}, {ctx.in[1]}, {ctx.in[2]}, {ctx.out[0], Access::Write}};
  ctx.dispatch(pipe, b, LayerNormPush{int32_t(rows), int32_t(c), int32_t(c), int32_t(c), eps_},
               {div_up(rows, kLocal), 1, 1}, 8.0 * rows * c);
}

std::vector<TensorDesc> Softmax::infer(const std::vector<TensorDesc>& in) const {
  expect_inputs(kind(), in, 1);
  expect_dtype(kind(), in, 0, DType::F32);
  return {in[0]};
}

void Softmax::record(RecordContext& ctx) const {
  const int64_t c = ctx.in_desc[0].dim(-1), rows = ctx.in_desc[0].numel() / c;
  const Pipeline& pipe = ctx.pipeline({"softmax", {BindingType::Storage, BindingType::Storage}, sizeof(SoftmaxPush), {kLocal}});
  std::vector<Binding> b = {{ctx.in[0]}, {ctx.out[0], Access::Write}};
  ctx.dispatch(pipe, b, SoftmaxPush{int32_t(rows), int32_t(c)}, {div_up(rows, kLocal), 1, 1}, 5.0 * rows * c);
}

}  // namespace vkpose
