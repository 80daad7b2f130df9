#include "engine/ops/relative_position.h"

#include <memory>

#include "engine/ops/grid.h"
#include "engine/ops/read_path.h"

namespace vkpose {
namespace {
constexpr int kLocal = 64;

struct RelativePositionPush {
  int32_t pairs, k, points;
};
}  // namespace

std::vector<TensorDesc> RelativePosition::infer(const std::vector<TensorDesc>& in) const {
  expect_inputs(kind(), in, 2);
  expect_float(kind(), in, 0);
  expect_dtype(kind(), in, 1, DType::I32);
  if (in[0].rank() != 2 || in[0].dim(1) != 3 || in[1].rank() != 2)
    shape_error(kind(), "xyz must be [M, 3] and index [R, K]", in);
  if (in[1].dim(0) > in[0].dim(0)) shape_error(kind(), "more queries (index rows) than points", in);
  if (in[1].numel() * kChannels >= (int64_t(1) << 31)) shape_error(kind(), "too large for 32-bit indexing", in);
  return {{DType::F32, {in[1].dim(0), in[1].dim(1), kChannels}}};
}

void RelativePosition::record(RecordContext& ctx) const {
  const int64_t pairs = ctx.in_desc[1].numel();
  const std::vector<ReadOperand> reads = {float_operand(ctx.in[0], ctx.in_desc[0].dtype, 1), {ctx.in[1], VK_FORMAT_R32_SINT}};
  const ReadPath path = choose_read_path(ctx.context.caps(), reads);
  const BindingType R = read_binding_type(path);
  const uint32_t f16 = f16_bindings({{0, ctx.in_desc[0].dtype}, {2, ctx.out_desc[0].dtype}});
  const Pipeline& pipe = ctx.pipeline(kernel_pipeline("relative_position", path, {R, R, BindingType::Storage},
                                                      sizeof(RelativePositionPush), {kLocal}, f16));
  std::vector<Binding> b = {read_binding(path, reads[0]), read_binding(path, reads[1]), {ctx.out[0], Access::Write}};
  ctx.dispatch(pipe, b, RelativePositionPush{int32_t(pairs), int32_t(ctx.in_desc[1].dim(1)), int32_t(ctx.in_desc[0].dim(0))},
               grid_1d(ctx.context.caps(), pairs, kLocal), 9.0 * pairs);
}

namespace ops {
Tensor relative_position(Graph& g, Tensor xyz, Tensor index, const std::string& name) {
  return g.add1(std::make_unique<RelativePosition>(), {xyz, index}, name);
}
}  // namespace ops

}  // namespace vkpose
