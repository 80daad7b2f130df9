#include "engine/ops/gather.h"

#include <memory>

#include "engine/ops/grid.h"
#include "engine/ops/read_path.h"

namespace vkpose {
namespace {
constexpr int kLocal = 64, kVec4sPerInvocation = 4;

struct GatherPush {
  int32_t rows, channels, src_rows, ldo, col0;
};

// One dispatch of gather_rows.comp: out[r, col0 + c] = max_k x[index[r*K + k], c]. Without an
// index (`index` == nullptr) row r of x is copied.
void record_gather(RecordContext& ctx, const BufferRegion& x, const TensorDesc& xd, const BufferRegion* index,
                   int64_t rows, int k, int64_t ldo, int64_t col0) {
  const int64_t c = xd.dim(-1), src_rows = xd.numel() / c;
  const bool vec4 = c % 4 == 0 && ldo % 4 == 0 && col0 % 4 == 0;
  const std::vector<ReadOperand> reads = {float_operand(x, xd.dtype, 4), float_operand(x, xd.dtype, 1),
                                          {index ? *index : x, VK_FORMAT_R32_SINT}};
  const ReadPath path = choose_read_path(ctx.context.caps(), reads);
  const BindingType R = read_binding_type(path), S = BindingType::Storage;
  const DType out_type = ctx.out_desc[0].dtype;
  const uint32_t f16 = f16_bindings({{0, xd.dtype}, {1, xd.dtype}, {3, out_type}, {4, out_type}});
  const Pipeline& pipe = ctx.pipeline(kernel_pipeline("gather_rows", path, {R, R, R, S, S}, sizeof(GatherPush),
                                                      {kLocal, k, index != nullptr, vec4, kVec4sPerInvocation}, f16));
  const BufferRegion out = ctx.out[0].padded(16);
  std::vector<Binding> b = {read_binding(path, reads[0]), read_binding(path, reads[1]), read_binding(path, reads[2]),
                            {out, Access::Write}, {out, Access::Write}};
  const int64_t chunks = ((c + 3) / 4 + kVec4sPerInvocation - 1) / kVec4sPerInvocation;
  ctx.dispatch(pipe, b, GatherPush{int32_t(rows), int32_t(c), int32_t(src_rows), int32_t(ldo), int32_t(col0)},
               grid_1d(ctx.context.caps(), rows * chunks, kLocal), double(rows) * c * (k - 1));
}

void check_32bit(const std::string& op, const std::vector<TensorDesc>& in) {
  for (const TensorDesc& d : in)
    if (d.numel() >= (int64_t(1) << 31)) shape_error(op, "tensor too large for 32-bit indexing", in);
}
}  // namespace

std::vector<TensorDesc> Concat::infer(const std::vector<TensorDesc>& in) const {
  size_t expected = 0;
  for (bool ix : indexed_) expected += ix ? 2 : 1;
  if (indexed_.empty() || in.size() != expected)
    shape_error(kind(), "expects " + std::to_string(expected) + " inputs for " + std::to_string(indexed_.size()) +
                            " parts (an indexed part takes {x, index})", in);
  check_32bit(kind(), in);
  Shape leading;
  int64_t rows = -1, channels = 0;
  for (size_t p = 0, i = 0; p < indexed_.size(); ++p) {
    const std::string part = "part " + std::to_string(p);
    expect_float(kind(), in, i);
    if (indexed_[p] ? in[i].rank() != 2 : in[i].rank() < 1)
      shape_error(kind(), part + (indexed_[p] ? ": gathered x must be [M, C]" : ": must have rank >= 1"), in);
    Shape lead;
    if (indexed_[p]) {
      expect_dtype(kind(), in, i + 1, DType::I32);
      lead = in[i + 1].shape;
    } else {
      lead = Shape(in[i].shape.begin(), in[i].shape.end() - 1);
    }
    if (rows < 0) {
      rows = numel(lead);
      leading = lead;
    } else if (numel(lead) != rows) {
      shape_error(kind(), part + " has " + std::to_string(numel(lead)) + " rows, part 0 has " + std::to_string(rows), in);
    }
    channels += in[i].dim(-1);
    i += indexed_[p] ? 2 : 1;
  }
  leading.push_back(channels);
  return {{DType::F32, leading}};
}

void Concat::record(RecordContext& ctx) const {
  const int64_t ldo = ctx.out_desc[0].dim(-1), rows = ctx.out_desc[0].numel() / ldo;
  int64_t col0 = 0;
  for (size_t p = 0, i = 0; p < indexed_.size(); ++p) {
    record_gather(ctx, ctx.in[i], ctx.in_desc[i], indexed_[p] ? &ctx.in[i + 1] : nullptr, rows, 1, ldo, col0);
    col0 += ctx.in_desc[i].dim(-1);
    i += indexed_[p] ? 2 : 1;
  }
}

std::vector<TensorDesc> GatherMax::infer(const std::vector<TensorDesc>& in) const {
  expect_inputs(kind(), in, 2);
  expect_float(kind(), in, 0);
  expect_dtype(kind(), in, 1, DType::I32);
  if (in[0].rank() != 2 || in[1].rank() != 2) shape_error(kind(), "x must be [M, C] and index [R, K]", in);
  if (in[1].dim(1) < 1 || in[1].dim(1) > 64) shape_error(kind(), "K (index columns) must be in 1..64", in);
  check_32bit(kind(), in);
  return {{DType::F32, {in[1].dim(0), in[0].dim(1)}}};
}

void GatherMax::record(RecordContext& ctx) const {
  const TensorDesc& idx = ctx.in_desc[1];
  record_gather(ctx, ctx.in[0], ctx.in_desc[0], &ctx.in[1], idx.dim(0), int(idx.dim(1)), ctx.in_desc[0].dim(1), 0);
}

namespace ops {

Tensor concat(Graph& g, const std::vector<ConcatPart>& parts, const std::string& name) {
  std::vector<bool> indexed;
  std::vector<Tensor> inputs;
  for (const ConcatPart& p : parts) {
    indexed.push_back(p.index.valid());
    inputs.push_back(p.x);
    if (p.index.valid()) inputs.push_back(p.index);
  }
  return g.add1(std::make_unique<Concat>(indexed), inputs, name);
}

Tensor gather_rows(Graph& g, Tensor x, Tensor index, const std::string& name) { return concat(g, {{x, index}}, name); }

Tensor gather_max(Graph& g, Tensor x, Tensor index, const std::string& name) {
  return g.add1(std::make_unique<GatherMax>(), {x, index}, name);
}

}  // namespace ops
}  // namespace vkpose
