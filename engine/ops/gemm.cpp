#include "engine/ops/gemm.h"

#include "engine/ops/gemm_kernel.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <span>
#include <thread>

#include "engine/device.h"
#include "core/error.h"
#include "engine/ops/read_path.h"

namespace vkpose {
namespace {

void check_extras(const std::string& op, const std::vector<TensorDesc>& in, bool has_bias, bool has_residual,
                  int64_t n, const Shape& out) {
  if (in.size() != 2 + size_t(has_bias) + size_t(has_residual))
    shape_error(op, std::string("expects inputs {A, B") + (has_bias ? ", bias" : "") + (has_residual ? ", residual" : "") + "}", in);
  if (has_bias) {
    expect_dtype(op, in, 2, DType::F32);
    if (in[2].rank() != 1 || in[2].dim(0) != n) shape_error(op, "bias must be [" + std::to_string(n) + "]", in);
  }
  if (has_residual && !(is_float(in.back().dtype) && in.back().shape == out))
    shape_error(op, "residual must be f32/f16" + shape_str(out), in);
}

// VKPOSE_GEMM_TILE, when set.
std::optional<GemmTiling> tile_override() {
  const char* env = std::getenv("VKPOSE_GEMM_TILE");
  if (!env) return std::nullopt;
  GemmTiling o;
  if (std::sscanf(env, "%dx%dx%dx%dx%d", &o.tm, &o.tn4, &o.xc, &o.local, &o.unroll) != 5 || o.tm <= 0 || o.tn4 <= 0 ||
      o.xc <= 0 || o.local % o.xc || o.unroll <= 0)
    throw Error(std::string("VKPOSE_GEMM_TILE='") + env + "' is not TMxTN4xXCxLOCALxUNROLL with LOCAL % XC == 0");
  return o;
}

// lavapipe (docs/LAVAPIPE.md): GFLOP/s of tools/bench gemm shapes, one tile forced
// at a time, on the 2-core machine while others used it (so only the ranking is meaningful):
//   tile TMxTN4xXCxLxU     16x4x8x64x2  32x4x8x64x1  32x2x1x64x1  16x4x1x64x2  16x2x2x64x2
//   307200x8x10 (RandLA)       0.16         -            4.7          0.75         1.0
//   307200x16x16               0.49         -            8.5          4.6          3.0
//   19200x64x32                3.6          -           14.5         13.5          7.4
//   19200x32x16                0.95         -            7.8          7.0          2.5
// Narrow problems: 8 columns per invocation and all 64 lanes along M, so no lane idles on
// columns past N. Wide dense GEMMs: TM32 (more FLOPs per B fetch); implicit convolutions keep
// TM16 U2 (3x3 256->256: 46 GFLOP/s against 27 for TM32, the per-tap row setup spills).
// Small problems (the bundled example's layers: M of 1,000-16,000) get one small tile: the default
// tiles' workgroups cover 2,048 rows, so a 1,200-row GEMM ran on one core, and big unrolled tiles
// are big kernels, which lavapipe optimises at every process start. Bundled example with every
// GEMM forced to TM32 TN4=2 / TM8 TN4=2: 130 / 69 ms a frame, 293 / 46 ms to create each GEMM
// pipeline. With this rule, paired runs on a noisy machine: whole `vkpose estimate` 1.42-1.77 s
// -> 0.70-0.84 s; LineMod frame unchanged or faster (matmul 5.1-5.8 s -> 4.5-4.9 s).
int64_t workgroups(const GemmTiling& t, const GemmShape& s) {
  return (s.M + t.rows() - 1) / t.rows() * ((s.N + t.cols() - 1) / t.cols()) * s.batch;
}

// Columns of C the workgroups along N compute (the last one's lanes past N idle).
int64_t padded_columns(const GemmTiling& t, int64_t n) { return (n + t.cols() - 1) / t.cols() * t.cols(); }

// Mesa 25's lavapipe (CpuFetchCalls): wide problems on 16 rows x 8 columns per invocation, 16
// invocations along N (128 columns, one 512-bit SIMD row of lanes), rows broadcast within
// subgroups (gemm_broadcast_lanes). Milliseconds of tools/bench shapes, idle 2-vCPU AVX-512 host,
// 512 bits, 2026-12-24, two rounds alike; the rule before broadcast (below), the same tile
// without and with broadcast, and Mesa 22.3.6's own rule:
//   shape                     25.0.7: rule  16x2x16x16x2  + broadcast   22.3.6: rule  + broadcast
//   1024x1024x1024                    97         93          33.4              34.2      86
//   19200x384x96 (fc1 s1)             77         74          28.1              36.4      82
//   19200x96x384 (fc2 s1)             91         80          28.0              26.4      78
//   1200x384x1536 (fc2 s3)            63         59          21.0              22.6      55
//   19200x128x320 (heads)             72         68          23.9              26.9      68
// (TN4=1 and TN4=4 tiles with broadcast: within 10 % / up to 2x slower.) A broadcast from a
// constant lane is a vector extract on 25.0.7 and much slower on 22.3.6, hence this rule only;
// with it, 96-column layers too take this tile (28.0 against 91 ms for TN4=3), though a quarter
// of its lanes idle there. Before broadcast, GFLOP/s on Mesa 25.0.7, tile forced, 2-core machine
// shared with two builds (so only the ranking is meaningful):
//   tile TMxTN4xXCxLxU         rule  16x2x16x16x2  16x4x16x16x1  16x4x8x8x1
//   1024x1024x1024             7.1      10.0          10.9          -
//   1200x384x1536 (fc2 s3)     6.5       8.9           8.8          -
//   300x768x3072 (fc2 s4)      4.1       4.7           6.4         2.6
//   19200x384x96 (fc1 s1)      4.2       5.2           3.4         2.7
//   19200x128x320 (heads)      4.8       5.7           2.7         3.1
//   Winograd 256->256 120x160 15.5      19.8          18.4        14.2
// 96-column layers keep the TN4=3 tile below (19200x288x96: 4.4 against 3.4 for 16x2x16x16x2;
// 19200x96x384: 6.0 against 4.7), so the column rule is the same on both lavapipes. On Mesa
// 22.3.6 the same tile is slower than its rule's (1024^3: 16.9 against 19.2 GFLOP/s).
constexpr GemmTiling kFetchCallsWideTile{16, 2, 16, 16, 2};

GemmTiling cpu_tile(const GemmShape& s, bool fetch_calls, bool broadcast) {
  const double flops = 2.0 * double(s.M) * double(s.N) * double(s.K) * double(s.batch);
  // Convolutions under 1 GFLOP (Swin's patch embedding: 0.18) share the dense GEMMs' tile: their
  // own would be one more pipeline, whose LLVM compile costs seconds at the first start.
  const bool conv_tile = s.taps > 1 && flops >= 1e9;
  GemmTiling t = s.N <= 64 ? GemmTiling{32, 2, 1, 64, 1} : conv_tile ? GemmTiling{16, 4, 8, 64, 2} : GemmTiling{32, 4, 8, 64, 1};
  const GemmTiling wide = t;
  // 96 columns a workgroup (TN4=3) where 128 would leave more lanes idle: Swin-T's widths are
  // multiples of 96, so 96-, 192- and 288-column layers ran with a quarter of their lanes idle.
  // Forced-tile sweep, 3 rounds (GFLOP/s, TN4=4 -> 3): 19200x96x384 12.4-14.5 -> 18.6-19.7,
  // 19200x288x96 7.9-8.9 -> 9.8-11.6; but 19200x128x320 15.7-19.9 -> 10.2-12.5, hence the rule.
  // tools/bench image_branch, 6 paired runs: Swin stage 1 and 2 faster in 5 of 6 (by 10-40 %).
  if (t.tn4 == 4) {
    GemmTiling narrower = t;
    narrower.tn4 = 3;
    if (padded_columns(narrower, s.N) < padded_columns(t, s.N)) t = narrower;
  }
  if (fetch_calls && s.N > 64 && (t == wide || broadcast)) t = kFetchCallsWideTile;
  // lavapipe runs one thread per host CPU (LP_NUM_THREADS, at most 16).
  const int64_t threads = std::clamp<int64_t>(std::thread::hardware_concurrency(), 1, 16);
  // One small tile for all of them, not a halved one per shape: every distinct tile is one more
  // pipeline to create at start-up. Below 128 MFLOP a big tile's speed is not worth its pipeline.
  if (workgroups(t, s) < 4 * threads || flops < 128e6) t = {8, 2, 1, 64, 1};
  return t;
}

// GPUs (not measured here: no GPU in this project's runs): 64x128 workgroup tiles of 128
// invocations; narrow problems get as few invocations along N as cover it.
GemmTiling gpu_tile(const GemmShape& s) {
  GemmTiling t{8, 2, 16, 128, 1};
  while (t.xc > 1 && t.cols() / 2 >= s.N) t.xc /= 2;
  if (s.N <= 4) t.tn4 = 1;
  return t;
}

// The tuner's tiles besides the rule's: lavapipe's measured shapes (narrow, dense, convolution,
// Swin's 96-column widths) and a GPU set around the 128-invocation rule.
const GemmTiling kCpuCandidates[] = {{32, 2, 1, 64, 1}, {16, 2, 1, 64, 1}, {8, 2, 1, 64, 1}, {32, 4, 8, 64, 1},
                                     {16, 4, 8, 64, 2}, {32, 3, 8, 64, 1}, {16, 3, 8, 64, 2}, {16, 4, 1, 64, 2},
                                     kFetchCallsWideTile};
const GemmTiling kGpuCandidates[] = {{8, 2, 16, 128, 1}, {8, 2, 8, 128, 1}, {8, 1, 16, 128, 1}, {4, 2, 16, 128, 1},
                                     {8, 4, 8, 128, 1},  {4, 4, 8, 64, 1},  {8, 2, 8, 64, 1},   {16, 2, 8, 128, 1}};

// The tile the device class's rule gives the shape.
GemmTiling rule_tile(const DeviceCaps& caps, const GemmShape& s) {
  const KernelPreferences& k = caps.preferences;
  if (k.gemm_tile_rule == GemmTileRule::Gpu) return gpu_tile(s);
  return cpu_tile(s, k.gemm_tile_rule == GemmTileRule::CpuFetchCalls, gemm_broadcast_lanes(caps, kFetchCallsWideTile) > 0);
}

}  // namespace

int gemm_broadcast_lanes(const DeviceCaps& caps, const GemmTiling& t) {
  const int s = int(caps.subgroup_size);
  const bool usable = caps.preferences.gemm_tile_rule == GemmTileRule::CpuFetchCalls && (s == 4 || s == 8 || s == 16) &&
                      has_subgroup_ops(caps, VK_SUBGROUP_FEATURE_BASIC_BIT | VK_SUBGROUP_FEATURE_BALLOT_BIT);
  return usable && t.xc % s == 0 && t.local % s == 0 && t.tm % s == 0 ? s : 0;
}

std::vector<GemmTiling> gemm_tile_candidates(const DeviceCaps& caps, const GemmShape& s) {
  const KernelPreferences& k = caps.preferences;
  std::vector<GemmTiling> out = {rule_tile(caps, s)};
  const uint32_t max_local = std::min(caps.max_workgroup_invocations, caps.max_workgroup_size[0]);
  auto fits = [&](const GemmTiling& t) {
    return uint32_t(t.local) <= max_local && t.cols() / 2 < std::max<int64_t>(s.N, 1) && t.rows() / 2 < std::max<int64_t>(s.M, 1);
  };
  for (const GemmTiling& t : k.gemm_tile_rule == GemmTileRule::Gpu ? std::span<const GemmTiling>(kGpuCandidates) : std::span<const GemmTiling>(kCpuCandidates))
    if (fits(t) && std::find(out.begin(), out.end(), t) == out.end()) out.push_back(t);
  return out;
}

const char* activation_name(Activation a) {
  switch (a) {
    case Activation::None: return "none";
    case Activation::Relu: return "relu";
    case Activation::LeakyRelu: return "leaky_relu";
    case Activation::Gelu: return "gelu";
  }
  return "?";
}

GemmTiling GemmTiling::for_device(const DeviceCaps& caps) { return for_problem(caps, {1024, 1024, 1024}); }

GemmTiling GemmTiling::for_problem(const DeviceCaps& caps, const GemmShape& s) {
  if (std::optional<GemmTiling> o = tile_override()) return *o;
  const KernelPreferences& k = caps.preferences;
  if (auto it = k.gemm_tiles.find(s); it != k.gemm_tiles.end()) return it->second;
  return rule_tile(caps, s);
}

std::string GemmTiling::str() const {
  char s[64];
  std::snprintf(s, sizeof s, "TM%d TN4=%d XC%d L%d U%d", tm, tn4, xc, local, unroll);
  return s;
}

std::vector<TensorDesc> MatMul::infer(const std::vector<TensorDesc>& in) const {
  if (in.size() < 2) shape_error(kind(), "expects inputs {A, B, [bias], [residual]}", in);
  expect_float(kind(), in, 0);
  expect_float(kind(), in, 1);
  if (in[0].rank() < 2 || in[1].rank() != 2) shape_error(kind(), "A must have rank >= 2 and B rank 2", in);
  const int64_t width = in[0].dim(-1), k = columns_.count < 0 ? width - columns_.offset : columns_.count;
  if (columns_.offset < 0 || k <= 0 || columns_.offset + k > width)
    shape_error(kind(), "column window [" + std::to_string(columns_.offset) + ", " +
                            std::to_string(columns_.offset + k) + ") outside A's " + std::to_string(width) + " columns", in);
  if (k != in[1].dim(0))
    shape_error(kind(), "inner dimensions differ: A has K=" + std::to_string(k) + ", B has K=" +
                            std::to_string(in[1].dim(0)), in);
  Shape out = in[0].shape;
  out.back() = in[1].dim(1);
  check_extras(kind(), in, has_bias_, has_residual_, in[1].dim(1), out);
  return {{DType::F32, out}};
}

// ctx.in = {A, B, [bias], [residual]}
static void bind_operands(RecordContext& ctx, GemmKernel& k, bool has_bias, bool has_residual) {
  k.a = ctx.in[0];
  k.b = ctx.in[1];
  if (has_bias) k.bias = ctx.in[2];
  if (has_residual) k.residual = ctx.in.back();
  k.c = ctx.out[0];
  k.a_type = ctx.in_desc[0].dtype, k.b_type = ctx.in_desc[1].dtype, k.c_type = ctx.out_desc[0].dtype;
  if (has_residual) k.residual_type = ctx.in_desc.back().dtype;
}

void MatMul::record(RecordContext& ctx) const {
  const int64_t width = ctx.in_desc[0].dim(-1), K = ctx.in_desc[1].dim(0), N = ctx.in_desc[1].dim(1);
  const int64_t M = ctx.in_desc[0].numel() / width;
  GemmKernel k = GemmKernel::dense(M, N, K);
  k.a_row_stride = width;
  k.a_offset = columns_.offset;
  k.epilogue = epilogue_;
  bind_operands(ctx, k, has_bias_, has_residual_);
  record_gemm_kernel(ctx, k);
}

std::string Conv2d::kind() const { return "conv2d"; }

std::vector<TensorDesc> Conv2d::infer(const std::vector<TensorDesc>& in) const {
  if (in.size() < 2) shape_error(kind(), "expects inputs {x, w, [bias], [residual]}", in);
  expect_float(kind(), in, 0);
  expect_float(kind(), in, 1);
  if (in[0].rank() != 3 || in[1].rank() != 4) shape_error(kind(), "x must be [H,W,Cin] and w [KH,KW,Cin,Cout]", in);
  if (in[0].dim(2) != in[1].dim(2))
    shape_error(kind(), "x has " + std::to_string(in[0].dim(2)) + " channels, w expects " + std::to_string(in[1].dim(2)), in);
  if (params_.stride < 1 || params_.pad < 0 || params_.pad_end < 0)
    shape_error(kind(), "stride must be >= 1 and padding >= 0", in);
  const int64_t oh = (in[0].dim(0) + params_.pad + params_.pad_end - in[1].dim(0)) / params_.stride + 1;
  const int64_t ow = (in[0].dim(1) + params_.pad + params_.pad_end - in[1].dim(1)) / params_.stride + 1;
  if (oh <= 0 || ow <= 0) shape_error(kind(), "kernel larger than the padded input", in);
  const Shape out = {oh, ow, in[1].dim(3)};
  check_extras(kind(), in, has_bias_, has_residual_, in[1].dim(3), out);
  return {{DType::F32, out}};
}

void Conv2d::record(RecordContext& ctx) const {
  const TensorDesc &x = ctx.in_desc[0], &w = ctx.in_desc[1], &y = ctx.out_desc[0];
  GemmKernel k;
  k.M = y.dim(0) * y.dim(1), k.N = w.dim(3), k.K = w.dim(0) * w.dim(1) * w.dim(2);
  k.cin = x.dim(2), k.h = x.dim(0), k.w = x.dim(1), k.ow = y.dim(1);
  k.kh = w.dim(0), k.kw = w.dim(1), k.stride_y = k.stride_x = params_.stride, k.pad = params_.pad;
  // A patch convolution (kernel width = stride, no horizontal padding, e.g. a ViT patch embedding)
  // on channels that are not a multiple of 4 would read them one at a time. Its taps along x are
  // then one contiguous run per output, so it is the same convolution over an image kw times
  // narrower with kw * cin channels and a kh x 1 kernel (the weights [kh, kw, cin, cout] are
  // already [kh, 1, kw * cin, cout]): 4 channels per read and the same sum in the same order.
  if (k.cin % 4 != 0 && k.kw > 1 && k.kw == k.stride_x && k.pad == 0 && k.w % k.kw == 0 && k.ow == k.w / k.kw &&
      (k.kw * k.cin) % 4 == 0) {
    k.cin *= k.kw, k.w /= k.kw, k.kw = 1, k.stride_x = 1;
  }
  k.epilogue = epilogue_;
  bind_operands(ctx, k, has_bias_, has_residual_);
  ctx.kind = "conv2d_" + std::to_string(w.dim(0)) + "x" + std::to_string(w.dim(1));
  record_gemm_kernel(ctx, k);
}

}  // namespace vkpose
