#include "engine/ops/knn.h"

#include <algorithm>
#include <memory>

#include "engine/device.h"
#include "engine/ops/grid.h"
#include "engine/ops/prefix_sum.h"
#include "engine/ops/read_path.h"

namespace vkpose {
namespace {
constexpr int kLocal = 64, kSetupLocal = 256, kUnroll = 4;  // kSetupLocal: preferred (single_workgroup_size)

// Grid cells per support point. Depth-image clouds are surfaces, so most cells of their
// bounding box are empty; about this many cells per point gives occupied cells of roughly k = 16
// points at the LineMod levels (measured with tools/bench, knn16/*).
constexpr double kCellsPerPoint = 8.0;

// Up to this many (support, query) pairs the tiled brute force beats building the grid on
// lavapipe (tools/bench knn16/*: 1200² pairs 2.3 ms brute force vs 4.0 ms grid, 4800² 113 vs 16).
constexpr double kBruteForcePairs = 4e6;
constexpr int kBruteUnroll = 8;

// Queries per brute-force invocation: more share each support fetch but keep more top-k lists live.
int queries_per_invocation(int k) { return k > 4 ? 2 : 4; }

struct BrutePush {
  int32_t m, nq, query_stride;
};
struct KnnPush {
  int32_t m, nq, query_stride;
};
struct SetupPush {
  int32_t m, max_cells;
};
struct PointsPush {
  int32_t m;
};

int64_t max_cells(int64_t m) { return std::max<int64_t>(1, int64_t(kCellsPerPoint * double(m))); }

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
  if (in[0].dim(0) > kMaxSupport)
    shape_error(kind(), "at most " + std::to_string(kMaxSupport) + " support points (see shaders/knn.comp)", in);
  if (in[0].dim(0) < k_)
    shape_error(kind(), "k = " + std::to_string(k_) + " exceeds the " + std::to_string(in[0].dim(0)) + " support points", in);
  return {{DType::I32, {in[1].dim(0), k_}}};
}

bool Knn::brute_force(const std::vector<TensorDesc>& in) const {
  if (method_ != Method::Auto) return method_ == Method::BruteForce;
  return double(in[0].dim(0)) * double(in[1].dim(0)) <= kBruteForcePairs;
}

std::vector<TensorDesc> Knn::scratch(const std::vector<TensorDesc>& in) const {
  if (brute_force(in)) return {};
  const int64_t m = in[0].dim(0), cells = max_cells(m);
  return {{DType::I32, {12}},         // KnnGrid
          {DType::I32, {cells + 1}},  // points per cell
          {DType::I32, {cells + 1}},  // first slot per cell (exclusive scan of the counts)
          {DType::I32, {m, 2}},       // cell and rank within the cell per point
          {DType::I32, {m, 4}}};      // points in cell order: x, y, z bits, index
}

void Knn::record(RecordContext& ctx) const {
  const TensorDesc &s = ctx.in_desc[0], &q = ctx.in_desc[1];
  const DeviceCaps& caps = ctx.context.caps();
  const int c = int(s.dim(1));
  const int64_t m = s.dim(0), cells = max_cells(m);
  // The search skips candidate batches by a subgroup vote where the device has one.
  const bool vote = has_subgroup_ops(caps, VK_SUBGROUP_FEATURE_BASIC_BIT | VK_SUBGROUP_FEATURE_VOTE_BIT);
  const ReadOperand support4{ctx.in[0], VK_FORMAT_R32G32B32A32_SFLOAT}, support1{ctx.in[0], VK_FORMAT_R32_SFLOAT};
  if (brute_force(ctx.in_desc)) {
    const int per = queries_per_invocation(k_);
    const ReadPath path = choose_read_path(caps, {support4, support1});
    const BindingType R = read_binding_type(path), S = BindingType::Storage;
    const Pipeline& pipe = ctx.pipeline({kernel_variant("knn_brute_force", path, vote), {R, R, S, S},
                                         sizeof(BrutePush), {kLocal, k_, per, c, kBruteUnroll}});
    const std::vector<Binding> b = {read_binding(path, support4), read_binding(path, support1), {ctx.in[1]},
                                    {ctx.out[0], Access::Write}};
    ctx.dispatch(pipe, b, BrutePush{int32_t(m), int32_t(q.dim(0)), int32_t(q.dim(1))},
                 grid_1d(caps, div_up(q.dim(0), per), kLocal), 8.0 * double(m) * double(q.dim(0)));
    return;
  }
  const BufferRegion &grid = ctx.scratch[0], &count = ctx.scratch[1], &start = ctx.scratch[2],
                     &cell_rank = ctx.scratch[3], &sorted = ctx.scratch[4];
  const ReadPath build = choose_read_path(caps, {support4, support1});
  const BindingType R = read_binding_type(build), S = BindingType::Storage;
  const Binding s4 = read_binding(build, support4), s1 = read_binding(build, support1);

  ctx.fill_zero(count, ctx.label + " cell counts");
  ctx.dispatch(ctx.pipeline({kernel_variant("knn_grid_setup", build), {R, R, S}, sizeof(SetupPush), {single_workgroup_size(caps, kSetupLocal), c}}),
               {s4, s1, {grid, Access::Write}}, SetupPush{int32_t(m), int32_t(cells)}, {1, 1, 1}, 0);
  ctx.dispatch(ctx.pipeline({kernel_variant("knn_grid_count", build), {R, R, S, S, S}, sizeof(PointsPush), {kLocal, c}}),
               {s4, s1, {grid}, {count, Access::ReadWrite}, {cell_rank, Access::Write}}, PointsPush{int32_t(m)},
               grid_1d(caps, m, kLocal), 0);
  record_exclusive_scan(ctx, count, start, cells + 1);
  ctx.dispatch(ctx.pipeline({kernel_variant("knn_grid_scatter", build), {R, R, S, S, S}, sizeof(PointsPush), {kLocal, c}}),
               {s4, s1, {start}, {cell_rank}, {sorted, Access::Write}}, PointsPush{int32_t(m)}, grid_1d(caps, m, kLocal),
               0);

  // The same tensor as support and query: search in cell order (see shaders/knn.comp).
  const bool self = ctx.in[0].buffer == ctx.in[1].buffer && ctx.in[0].offset == ctx.in[1].offset && s == q;
  const ReadOperand sorted_points{sorted, VK_FORMAT_R32G32B32A32_UINT}, cell_start{start, VK_FORMAT_R32_SINT};
  const ReadPath path = choose_read_path(caps, {sorted_points, cell_start});
  const BindingType T = read_binding_type(path);
  const Pipeline& pipe = ctx.pipeline(
      {kernel_variant("knn", path, vote), {T, T, S, S, S}, sizeof(KnnPush), {kLocal, k_, int(self), kUnroll}});
  ctx.dispatch(pipe,
               {read_binding(path, sorted_points), read_binding(path, cell_start), {grid}, {ctx.in[1]},
                {ctx.out[0], Access::Write}},
               KnnPush{int32_t(m), int32_t(q.dim(0)), int32_t(q.dim(1))}, grid_1d(caps, q.dim(0), kLocal), 0);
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
  ctx.copy(ctx.in[0].sub(0, bytes), ctx.out[0].sub(0, bytes), ctx.label);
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
