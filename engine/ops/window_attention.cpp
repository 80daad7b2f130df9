#include "engine/ops/window_attention.h"

#include <cmath>

#include "engine/device.h"
#include "engine/ops/grid.h"
#include "engine/ops/read_path.h"

namespace vkpose {
namespace {
constexpr int kLocal = 64;

struct WindowAttentionPush {
  int32_t h, w, hp, wp, ws, shift, windows_x, heads, c4, groups, total;
  float scale, mask_value;
};

// Queries per invocation (engine/kernel_preferences.h): a window row shares each k/v fetch. The
// shape's tuned variant, else the device class's.
int queries_per_invocation(const DeviceCaps& caps, const AttentionShape& shape) {
  const KernelPreferences& k = caps.preferences;
  const auto tuned = k.attention_variants.find(shape);
  const AttentionQueries q = tuned != k.attention_variants.end() ? tuned->second : k.attention_queries;
  return q == AttentionQueries::WindowRow ? int(shape.window) : 1;
}
}  // namespace

std::vector<AttentionQueries> attention_query_candidates() { return {AttentionQueries::One, AttentionQueries::WindowRow}; }

std::vector<TensorDesc> WindowAttention::infer(const std::vector<TensorDesc>& in) const {
  expect_inputs(kind(), in, 3);
  for (size_t i = 0; i < 3; ++i) expect_float(kind(), in, i);
  if (in[0].rank() != 3 || in[0].dim(2) % 3) shape_error(kind(), "qkv must be [h, w, 3C]", in);
  const int64_t c = in[0].dim(2) / 3, span = 2 * p_.window - 1;
  if (p_.heads <= 0 || c % (4 * p_.heads))
    shape_error(kind(), "C=" + std::to_string(c) + " must split into " + std::to_string(p_.heads) +
                            " heads of a multiple of 4 channels", in);
  if (p_.window <= 0 || p_.shift < 0 || p_.shift >= p_.window) shape_error(kind(), "need window > shift >= 0", in);
  if (in[1].shape != Shape{3 * c}) shape_error(kind(), "qkv_bias must be [3C]", in);
  if (in[2].shape != Shape{span * span, p_.heads})
    shape_error(kind(), "relative position bias table must be [" + std::to_string(span * span) + ", heads]", in);
  return {{DType::F32, {in[0].dim(0), in[0].dim(1), c}}};
}

void WindowAttention::record(RecordContext& ctx) const {
  const TensorDesc& x = ctx.in_desc[0];
  const int h = int(x.dim(0)), w = int(x.dim(1)), c = int(x.dim(2) / 3), ws = p_.window;
  const int hp = (h + ws - 1) / ws * ws, wp = (w + ws - 1) / ws * ws;
  const int hd = c / p_.heads;
  const DeviceCaps& caps = ctx.context.caps();
  const AttentionShape shape{h, w, c, p_.heads, ws};
  if (auto* log = caps.preferences.problem_log.attention) log->emplace(shape, AttentionProblem{p_, ctx.in_desc});
  const int tq = queries_per_invocation(caps, shape);
  const int groups = (ws * ws + tq - 1) / tq;
  const int windows = (hp / ws) * (wp / ws);
  const int total = windows * p_.heads * groups;
  const std::vector<ReadOperand> reads = {float_operand(ctx.in[0], x.dtype, 4),
                                          float_operand(ctx.in[1], ctx.in_desc[1].dtype, 4),
                                          float_operand(ctx.in[2], ctx.in_desc[2].dtype, 1)};
  const ReadPath path = choose_read_path(ctx.context.caps(), reads);
  const BindingType R = read_binding_type(path);
  const uint32_t f16 = f16_bindings({{0, x.dtype}, {1, ctx.in_desc[1].dtype}, {2, ctx.in_desc[2].dtype},
                                     {3, ctx.out_desc[0].dtype}});
  const Pipeline& pipe = ctx.pipeline(kernel_pipeline("window_attention", path, {R, R, R, BindingType::Storage},
                                                      sizeof(WindowAttentionPush), {kLocal, hd / 4, tq}, f16));
  std::vector<Binding> b = {read_binding(path, reads[0]), read_binding(path, reads[1]), read_binding(path, reads[2]),
                            {ctx.out[0], Access::Write}};
  WindowAttentionPush push{h, w, hp, wp, ws, p_.shift, wp / ws, p_.heads, c / 4, groups, total,
                           1.f / std::sqrt(float(hd)), p_.mask_value};
  // q.k and p.v: 4 * hd flops per (query, key) pair.
  const double flops = 4.0 * windows * p_.heads * double(ws * ws) * (ws * ws) * hd;
  ctx.dispatch(pipe, b, push, grid_1d(ctx.context.caps(), total, kLocal), flops);
}

}  // namespace vkpose
