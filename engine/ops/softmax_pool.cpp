#include "engine/ops/softmax_pool.h"

#include <memory>

#include "engine/ops/grid.h"
#include "engine/ops/read_path.h"

namespace vkpose {
namespace {
constexpr int kLocal = 64, kMaxK = 64;

struct SoftmaxPoolPush {
  int32_t rows, channels;
};
}  // namespace

std::vector<TensorDesc> SoftmaxPool::infer(const std::vector<TensorDesc>& in) const {
  expect_inputs(kind(), in, 2);
  expect_float(kind(), in, 0);
  expect_float(kind(), in, 1);
  if (in[0].rank() != 3 || in[0].shape != in[1].shape) shape_error(kind(), "x and scores must both be [R, K, C]", in);
  if (in[0].dim(1) < 1 || in[0].dim(1) > kMaxK) shape_error(kind(), "K must be in 1..64", in);
  if (in[0].numel() >= (int64_t(1) << 31)) shape_error(kind(), "too large for 32-bit indexing", in);
  return {{DType::F32, {in[0].dim(0), in[0].dim(2)}}};
}

void SoftmaxPool::record(RecordContext& ctx) const {
  const TensorDesc& x = ctx.in_desc[0];
  const int64_t rows = x.dim(0), k = x.dim(1), c = x.dim(2);
  const DType x_type = x.dtype, s_type = ctx.in_desc[1].dtype, y_type = ctx.out_desc[0].dtype;
  const std::vector<ReadOperand> reads = {float_operand(ctx.in[0], x_type, 4), float_operand(ctx.in[0], x_type, 1),
                                          float_operand(ctx.in[1], s_type, 4), float_operand(ctx.in[1], s_type, 1)};
  const ReadPath path = choose_read_path(ctx.context.caps(), reads);
  const BindingType R = read_binding_type(path), S = BindingType::Storage;
  const uint32_t f16 = f16_bindings({{0, x_type}, {1, x_type}, {2, s_type}, {3, s_type}, {4, y_type}, {5, y_type}});
  const Pipeline& pipe = ctx.pipeline(kernel_pipeline("softmax_pool", path, {R, R, R, R, S, S}, sizeof(SoftmaxPoolPush),
                                                      {kLocal, int(k), c % 4 == 0}, f16));
  const BufferRegion y = ctx.out[0].padded(16);
  std::vector<Binding> b = {read_binding(path, reads[0]), read_binding(path, reads[1]), read_binding(path, reads[2]),
                            read_binding(path, reads[3]), {y, Access::Write},          {y, Access::Write}};
  ctx.dispatch(pipe, b, SoftmaxPoolPush{int32_t(rows), int32_t(c)}, grid_1d(ctx.context.caps(), rows * ((c + 3) / 4), kLocal),
               5.0 * rows * k * c);
}

namespace ops {
Tensor softmax_pool(Graph& g, Tensor x, Tensor scores, const std::string& name) {
  return g.add1(std::make_unique<SoftmaxPool>(), {x, scores}, name);
}
}  // namespace ops

}  // namespace vkpose
