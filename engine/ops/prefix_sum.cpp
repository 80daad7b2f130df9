#include "engine/ops/prefix_sum.h"

#include <memory>

#include "core/error.h"
#include "engine/ops/grid.h"

namespace vkpose {
namespace {
constexpr int kLocal = 256;  // preferred (single_workgroup_size)
struct ScanPush {
  int32_t n;
};
}  // namespace

void record_exclusive_scan(RecordContext& ctx, const BufferRegion& x, const BufferRegion& y, int64_t n) {
  if (n < 1 || n >= (int64_t(1) << 31)) throw Error(ctx.label + ": exclusive scan of " + std::to_string(n) + " values");
  const Pipeline& pipe = ctx.pipeline({"prefix_sum", {BindingType::Storage, BindingType::Storage}, sizeof(ScanPush), {single_workgroup_size(ctx.context.caps(), kLocal)}});
  ctx.dispatch(pipe, {{x.padded(16)}, {y.padded(16), Access::Write}}, ScanPush{int32_t(n)}, {1, 1, 1}, double(n));
}

std::vector<TensorDesc> ExclusiveScan::infer(const std::vector<TensorDesc>& in) const {
  expect_inputs(kind(), in, 1);
  expect_dtype(kind(), in, 0, DType::I32);
  if (in[0].rank() != 1 || in[0].dim(0) < 1) shape_error(kind(), "input must be a non-empty vector", in);
  if (in[0].dim(0) >= (int64_t(1) << 31)) shape_error(kind(), "too many values for 32-bit indexing", in);
  return {in[0]};
}

void ExclusiveScan::record(RecordContext& ctx) const {
  record_exclusive_scan(ctx, ctx.in[0], ctx.out[0], ctx.in_desc[0].dim(0));
}

namespace ops {
Tensor exclusive_scan(Graph& g, Tensor x, const std::string& name) {
  return g.add1(std::make_unique<ExclusiveScan>(), {x}, name);
}
}  // namespace ops

}  // namespace vkpose
