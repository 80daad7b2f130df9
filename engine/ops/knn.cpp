#include "engine/ops/knn.h"

#include <memory>

namespace vkpose {
namespace {
constexpr int kLocal = 64, kUnroll = 8;

struct KnnPush {
  int32_t m, nq, query_stride;
};

// Queries per invocation: more share each support fetch but keep more top-k lists live.
int queries_per_invocation(int k) { return k > 4 ? 2 : 4; }

void expect_points(const std::string& op, const std::vector<TensorDesc>& in, size_t i) {
  expect_dtype(op, in, i, DType::F32);
  if (in[i].rank() != 2 || (in[i].dim(1) != 3 && in[i].dim(1) != 4) || in[i].dim(0) < 1)
    shape_error(op, "input " + std::to_string(i) + " must be [rows, 3] or [rows, 4] points", in);
  if (in[i].numel() >= (int64_t(1) << 31)) shape_error(op, "too many points for 32-bit indexing", in);
}
}  // namespace

std::vector<TensorDesc> Knn::infer(const std::vector<TensorDesc>& in) const {
  expect_inputs(kind(), in, 2);
  expect_points(kind(), in, 0);
  expect_points(kind(), in, 1);
  if (k_ < 1 || k_ > 64) shape_error(kind(), "k must be in 1..64, got " + std::to_string(k_), in);
  if (in[0].dim(0) < k_)
    shape_error(kind(), "k = " + std::to_string(k_) + " exceeds the " + std::to_string(in[0].dim(0)) + " support points", in);
  return {{DType::I32, {in[1].dim(0), k_}}};
}

void Knn::record(RecordContext& ctx) const {
  const TensorDesc &s = ctx.in_desc[0], &q = ctx.in_desc[1];
  const int c = int(s.dim(1)), per = queries_per_invocation(k_);
  const Pipeline& pipe = ctx.pipeline({"knn",
                                       {BindingType::UniformTexel, BindingType::UniformTexel, BindingType::Storage,
                                        BindingType::Storage},
                                       sizeof(KnnPush), {kLocal, k_, per, c, kUnroll}});
  const std::vector<Binding> b = {
      {ctx.in[0], Access::Read, BindingType::UniformTexel, VK_FORMAT_R32G32B32A32_SFLOAT},
      {ctx.in[0], Access::Read, BindingType::UniformTexel, VK_FORMAT_R32_SFLOAT},
      {ctx.in[1]},
      {ctx.out[0], Access::Write}};
  ctx.dispatch(pipe, b, KnnPush{int32_t(s.dim(0)), int32_t(q.dim(0)), int32_t(q.dim(1))},
               {div_up(q.dim(0), int64_t(kLocal) * per), 1, 1}, 8.0 * double(s.dim(0)) * double(q.dim(0)));
}

std::vector<TensorDesc> SliceRows::infer(const std::vector<TensorDesc>& in) const {
  expect_inputs(kind(), in, 1);
  if (in[0].rank() < 1 || rows_ < 1 || rows_ > in[0].dim(0))
    shape_error(kind(), "cannot take the first " + std::to_string(rows_) + " rows", in);
  TensorDesc out = in[0];
  out.shape[0] = rows_;
  return {out};
}

void SliceRows::record(RecordContext& ctx) const {
  const VkDeviceSize bytes = ctx.out_desc[0].bytes();
  ctx.commands.copy(ctx.in[0].sub(0, bytes), ctx.out[0].sub(0, bytes), ctx.label);
}

namespace ops {
Tensor knn(Graph& g, Tensor support, Tensor query, int k, const std::string& name) {
  return g.add1(std::make_unique<Knn>(k), {support, query}, name);
}
Tensor slice_rows(Graph& g, Tensor x, int64_t rows, const std::string& name) {
  return g.add1(std::make_unique<SliceRows>(rows), {x}, name);
}
}  // namespace ops

}  // namespace vkpose
