#include "engine/ops/elementwise.h"

#include "engine/ops/grid.h"
#include "engine/ops/read_path.h"

namespace vkpose {
namespace {
constexpr int kLocal = 64, kVec4sPerInvocation = 4;

struct ElementwisePush {
  int32_t n4;
  float alpha;
};

void record_elementwise(RecordContext& ctx, int op, const Epilogue& e, const BufferRegion& y) {
  const int64_t n4 = (ctx.out_desc[0].numel() + 3) / 4;
  const DType y_type = op == 0 ? ctx.in_desc[1].dtype : ctx.in_desc[0].dtype;
  const uint32_t f16 = f16_bindings({{0, ctx.in_desc[0].dtype}, {1, y_type}, {2, ctx.out_desc[0].dtype}});
  // No read-only operand is a texel buffer: the path only names the module (no `.ssbo`).
  const Pipeline& pipe = ctx.pipeline(kernel_pipeline("elementwise", ReadPath::Texel,
                                                      {BindingType::Storage, BindingType::Storage, BindingType::Storage},
                                                      sizeof(ElementwisePush), {kLocal, op, int(e.act), kVec4sPerInvocation},
                                                      f16));
  const BufferRegion x = ctx.in[0].padded(16);
  std::vector<Binding> b = {{x, Access::Read}, {y.padded(16), Access::Read}, {ctx.out[0].padded(16), Access::Write}};
  ctx.dispatch(pipe, b, ElementwisePush{int32_t(n4), e.alpha}, grid_1d(ctx.context.caps(), div_up(n4, kVec4sPerInvocation), kLocal),
               double(ctx.out_desc[0].numel()));
}
}  // namespace

std::vector<TensorDesc> Add::infer(const std::vector<TensorDesc>& in) const {
  expect_inputs(kind(), in, 2);
  expect_float(kind(), in, 0);
  expect_float(kind(), in, 1);
  if (in[0].shape != in[1].shape) shape_error(kind(), "operands must have the same shape", in);
  return {{DType::F32, in[0].shape}};
}

void Add::record(RecordContext& ctx) const { record_elementwise(ctx, 0, {}, ctx.in[1]); }

std::vector<TensorDesc> Activate::infer(const std::vector<TensorDesc>& in) const {
  expect_inputs(kind(), in, 1);
  expect_float(kind(), in, 0);
  return {{DType::F32, in[0].shape}};
}

void Activate::record(RecordContext& ctx) const { record_elementwise(ctx, 1, e_, ctx.in[0]); }

}  // namespace vkpose
