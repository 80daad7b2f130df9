#include "engine/ops/norm.h"

#include "engine/device.h"
#include "core/error.h"
#include "engine/ops/grid.h"
#include "engine/ops/read_path.h"

namespace vkpose {
namespace {
constexpr int kLocal = 64;
constexpr int kUnroll = 4;  // texel fetches per loop trip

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
  for (size_t i = 0; i < 3; ++i) expect_float(kind(), in, i);
  const int64_t c = in[0].dim(-1);
  if (in[1].shape != Shape{c} || in[2].shape != Shape{c})
    shape_error(kind(), "gamma and beta must be [" + std::to_string(c) + "]", in);
  return {{DType::F32, in[0].shape}};
}

void LayerNorm::record(RecordContext& ctx) const {
  const int64_t c = ctx.in_desc[0].dim(-1), rows = ctx.in_desc[0].numel() / c;
  const bool vec = c % 4 == 0;  // 4 channels per texel fetch and vec4 stores
  const int lanes = vec ? 4 : 1;
  const std::vector<ReadOperand> reads = {float_operand(ctx.in[0], ctx.in_desc[0].dtype, lanes),
                                          float_operand(ctx.in[1], ctx.in_desc[1].dtype, lanes),
                                          float_operand(ctx.in[2], ctx.in_desc[2].dtype, lanes)};
  const ReadPath path = choose_read_path(ctx.context.caps(), reads);
  const BindingType R = read_binding_type(path), S = BindingType::Storage;
  const DType y_type = ctx.out_desc[0].dtype;
  const uint32_t f16 = f16_bindings({{0, ctx.in_desc[0].dtype}, {1, ctx.in_desc[1].dtype}, {2, ctx.in_desc[2].dtype},
                                     {3, y_type}, {4, y_type}});
  const Pipeline& pipe =
      ctx.pipeline(kernel_pipeline("layernorm", path, {R, R, R, S, S}, sizeof(LayerNormPush), {kLocal, vec, kUnroll}, f16));
  const BufferRegion y = ctx.out[0].padded(16);
  std::vector<Binding> b = {read_binding(path, reads[0]), read_binding(path, reads[1]), read_binding(path, reads[2]),
                            {y, Access::Write}, {y, Access::Write}};
  ctx.dispatch(pipe, b, LayerNormPush{int32_t(rows), int32_t(c), int32_t(c), int32_t(c), eps_},
               grid_1d(ctx.context.caps(), rows, kLocal), 8.0 * rows * c);
}

std::vector<TensorDesc> Softmax::infer(const std::vector<TensorDesc>& in) const {
  expect_inputs(kind(), in, 1);
  expect_float(kind(), in, 0);
  return {{DType::F32, in[0].shape}};
}

void Softmax::record(RecordContext& ctx) const {
  const int64_t c = ctx.in_desc[0].dim(-1), rows = ctx.in_desc[0].numel() / c;
  const bool vec = c % 4 == 0;  // 4 values per texel fetch and vec4 stores
  const ReadOperand x = float_operand(ctx.in[0], ctx.in_desc[0].dtype, vec ? 4 : 1);
  const ReadPath path = choose_read_path(ctx.context.caps(), {x});
  const BindingType S = BindingType::Storage;
  const DType y_type = ctx.out_desc[0].dtype;
  const uint32_t f16 = f16_bindings({{0, ctx.in_desc[0].dtype}, {1, y_type}, {2, y_type}});
  const Pipeline& pipe = ctx.pipeline(kernel_pipeline("softmax", path, {read_binding_type(path), S, S},
                                                      sizeof(SoftmaxPush), {kLocal, vec, kUnroll}, f16));
  const BufferRegion y = ctx.out[0].padded(16);
  std::vector<Binding> b = {read_binding(path, x), {y, Access::Write}, {y, Access::Write}};
  ctx.dispatch(pipe, b, SoftmaxPush{int32_t(rows), int32_t(c)}, grid_1d(ctx.context.caps(), rows, kLocal),
               5.0 * rows * c);
}

}  // namespace vkpose
