#include "engine/ops/norm.h"

#include "engine/device.h"
#include "engine/error.h"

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
  for (size_t i = 0; i < 3; ++i) expect_dtype(kind(), in, i, DType::F32);
  const int64_t c = in[0].dim(-1);
  if (in[1].shape != Shape{c} || in[2].shape != Shape{c})
    shape_error(kind(), "gamma and beta must be [" + std::to_string(c) + "]", in);
  return {in[0]};
}

void LayerNorm::record(RecordContext& ctx) const {
  const int64_t c = ctx.in_desc[0].dim(-1), rows = ctx.in_desc[0].numel() / c;
  const bool vec = c % 4 == 0;  // 4 channels per texel fetch and vec4 stores
  const VkFormat format = vec ? VK_FORMAT_R32G32B32A32_SFLOAT : VK_FORMAT_R32_SFLOAT;
  if (uint64_t(rows * c / (vec ? 4 : 1)) > ctx.context.caps().max_texel_buffer_elements)
    throw Error("layer_norm: input " + shape_str(ctx.in_desc[0].shape) + " exceeds the device's texel buffer size");
  const Pipeline& pipe = ctx.pipeline({"layernorm",
                                       {BindingType::UniformTexel, BindingType::UniformTexel, BindingType::UniformTexel,
                                        BindingType::Storage, BindingType::Storage},
                                       sizeof(LayerNormPush),
                                       {kLocal, vec, kUnroll}});
  const BufferRegion y = ctx.out[0].padded(16);
  std::vector<Binding> b = {{ctx.in[0], Access::Read, BindingType::UniformTexel, format},
                            {ctx.in[1], Access::Read, BindingType::UniformTexel, format},
                            {ctx.in[2], Access::Read, BindingType::UniformTexel, format},
                            {y, Access::Write, BindingType::Storage},
                            {y, Access::Write, BindingType::Storage}};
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
  const bool vec = c % 4 == 0;  // 4 values per texel fetch and vec4 stores
  if (uint64_t(rows * c / (vec ? 4 : 1)) > ctx.context.caps().max_texel_buffer_elements)
    throw Error("softmax: input " + shape_str(ctx.in_desc[0].shape) + " exceeds the device's texel buffer size");
  const Pipeline& pipe = ctx.pipeline({"softmax",
                                       {BindingType::UniformTexel, BindingType::Storage, BindingType::Storage},
                                       sizeof(SoftmaxPush),
                                       {kLocal, vec, kUnroll}});
  const BufferRegion y = ctx.out[0].padded(16);
  std::vector<Binding> b = {{ctx.in[0], Access::Read, BindingType::UniformTexel,
                             vec ? VK_FORMAT_R32G32B32A32_SFLOAT : VK_FORMAT_R32_SFLOAT},
                            {y, Access::Write, BindingType::Storage},
                            {y, Access::Write, BindingType::Storage}};
  ctx.dispatch(pipe, b, SoftmaxPush{int32_t(rows), int32_t(c)}, {div_up(rows, kLocal), 1, 1}, 5.0 * rows * c);
}

}  // namespace vkpose
