#include "engine/ops/resample.h"

#include <memory>

#include "engine/ops/grid.h"
#include "engine/ops/read_path.h"

namespace vkpose {
namespace {
constexpr int kLocal = 64;

struct BilinearPush {
  int32_t h, w, channels, oh, ow, outputs;
  float scale_y, scale_x;
};
struct GridPush {
  int32_t h, w, channels, oh, ow;
};

void expect_image(const std::string& op, const std::vector<TensorDesc>& in) {
  expect_float(op, in, 0);
  if (in[0].rank() != 3) shape_error(op, "x must be a channels-last image [h, w, C]", in);
}

// Shared by ResizeBilinear and SampleAtPixels: ctx.in = {x, pixels or addend (optional)}.
void record_bilinear(RecordContext& ctx, int64_t oh, int64_t ow, bool at_pixels, bool has_addend) {
  const TensorDesc& x = ctx.in_desc[0];
  const int64_t c = x.dim(2), outputs = at_pixels ? ctx.in_desc[1].numel() : oh * ow;
  const bool vec4 = c % 4 == 0;
  // Unused operands are bound to x, never read.
  const BufferRegion pixels = at_pixels ? ctx.in[1] : ctx.in[0];
  const BufferRegion addend = has_addend ? ctx.in[1].padded(16) : ctx.in[0].padded(16);
  const BufferRegion out = ctx.out[0].padded(16);
  const DType x_type = x.dtype, out_type = ctx.out_desc[0].dtype;
  const std::vector<ReadOperand> reads = {float_operand(ctx.in[0], x_type, 4), float_operand(ctx.in[0], x_type, 1),
                                          {pixels, VK_FORMAT_R32_SINT}};
  const ReadPath path = choose_read_path(ctx.context.caps(), reads);
  const BindingType R = read_binding_type(path), S = BindingType::Storage;
  const uint32_t f16 = f16_bindings({{0, x_type}, {1, x_type}, {3, has_addend ? ctx.in_desc[1].dtype : x_type},
                                     {4, out_type}, {5, out_type}});
  const Pipeline& pipe = ctx.pipeline(kernel_pipeline("bilinear", path, {R, R, R, S, S, S}, sizeof(BilinearPush),
                                                      {kLocal, at_pixels, has_addend, vec4}, f16));
  std::vector<Binding> b = {read_binding(path, reads[0]), read_binding(path, reads[1]), read_binding(path, reads[2]),
                            {addend, Access::Read},       {out, Access::Write},         {out, Access::Write}};
  BilinearPush push{int32_t(x.dim(0)), int32_t(x.dim(1)), int32_t(c), int32_t(oh), int32_t(ow), int32_t(outputs),
                    float(x.dim(0)) / float(oh), float(x.dim(1)) / float(ow)};
  ctx.dispatch(pipe, b, push, grid_1d(ctx.context.caps(), outputs * ((c + 3) / 4), kLocal), 7.0 * outputs * c);
}

void record_grid(RecordContext& ctx, const char* shader, int64_t items) {
  const TensorDesc &x = ctx.in_desc[0], &y = ctx.out_desc[0];
  const uint32_t f16 = f16_bindings({{0, x.dtype}, {1, y.dtype}});
  // Storage buffers only: the path only names the module (no `.ssbo`).
  const Pipeline& pipe = ctx.pipeline(kernel_pipeline(shader, ReadPath::Texel, {BindingType::Storage, BindingType::Storage},
                                                      sizeof(GridPush), {kLocal}, f16));
  std::vector<Binding> b = {{ctx.in[0]}, {ctx.out[0], Access::Write}};
  GridPush push{int32_t(x.dim(0)), int32_t(x.dim(1)), int32_t(x.dim(2)), int32_t(y.dim(0)), int32_t(y.dim(1))};
  ctx.dispatch(pipe, b, push, grid_1d(ctx.context.caps(), items, kLocal), double(x.numel()));
}
}  // namespace

std::vector<TensorDesc> ResizeBilinear::infer(const std::vector<TensorDesc>& in) const {
  if (in.size() != 1 && in.size() != 2) shape_error(kind(), "expects {x} or {x, addend}", in);
  expect_image(kind(), in);
  if (oh_ <= 0 || ow_ <= 0) shape_error(kind(), "output size must be positive", in);
  const TensorDesc out{DType::F32, {oh_, ow_, in[0].dim(2)}};
  if (in.size() == 2 && !(is_float(in[1].dtype) && in[1].shape == out.shape))
    shape_error(kind(), "addend must be " + out.str(), in);
  if (in.size() == 2 && in[0].dim(2) % 4) shape_error(kind(), "an addend needs C % 4 == 0", in);
  return {out};
}

void ResizeBilinear::record(RecordContext& ctx) const { record_bilinear(ctx, oh_, ow_, false, ctx.in.size() == 2); }

std::vector<TensorDesc> SampleAtPixels::infer(const std::vector<TensorDesc>& in) const {
  expect_inputs(kind(), in, 2);
  expect_image(kind(), in);
  expect_dtype(kind(), in, 1, DType::I32);
  if (in[1].rank() != 1) shape_error(kind(), "pixels must be [N]", in);
  if (oh_ <= 0 || ow_ <= 0) shape_error(kind(), "output size must be positive", in);
  return {{DType::F32, {in[1].dim(0), in[0].dim(2)}}};
}

void SampleAtPixels::record(RecordContext& ctx) const { record_bilinear(ctx, oh_, ow_, true, false); }

std::vector<TensorDesc> AdaptiveAvgPool::infer(const std::vector<TensorDesc>& in) const {
  expect_inputs(kind(), in, 1);
  expect_image(kind(), in);
  // Larger outputs than inputs are allowed (PyTorch repeats pixels across overlapping bins).
  if (oh_ <= 0 || ow_ <= 0) shape_error(kind(), "output size must be positive", in);
  return {{DType::F32, {oh_, ow_, in[0].dim(2)}}};
}

void AdaptiveAvgPool::record(RecordContext& ctx) const {
  record_grid(ctx, "adaptive_avg_pool", ctx.out_desc[0].numel());
}

std::vector<TensorDesc> PatchMerge::infer(const std::vector<TensorDesc>& in) const {
  expect_inputs(kind(), in, 1);
  expect_image(kind(), in);
  return {{DType::F32, {(in[0].dim(0) + 1) / 2, (in[0].dim(1) + 1) / 2, 4 * in[0].dim(2)}}};
}

void PatchMerge::record(RecordContext& ctx) const { record_grid(ctx, "patch_merge", ctx.out_desc[0].numel() / 4); }

namespace ops {
Tensor resize_bilinear(Graph& g, Tensor x, int64_t oh, int64_t ow, Tensor addend, const std::string& name) {
  std::vector<Tensor> in = {x};
  if (addend.valid()) in.push_back(addend);
  return g.add1(std::make_unique<ResizeBilinear>(oh, ow), in, name);
}
Tensor sample_at_pixels(Graph& g, Tensor x, Tensor pixels, int64_t oh, int64_t ow, const std::string& name) {
  return g.add1(std::make_unique<SampleAtPixels>(oh, ow), {x, pixels}, name);
}
Tensor adaptive_avg_pool(Graph& g, Tensor x, int64_t oh, int64_t ow, const std::string& name) {
  return g.add1(std::make_unique<AdaptiveAvgPool>(oh, ow), {x}, name);
}
Tensor patch_merge(Graph& g, Tensor x, const std::string& name) {
  return g.add1(std::make_unique<PatchMerge>(), {x}, name);
}
}  // namespace ops

}  // namespace vkpose
