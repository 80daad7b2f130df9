#version 450
// vkpose-variants: ssbo nosubgroup f16
// C[M, N] = act(A'[M, K] * B[K, N] + bias) + R, where A' is the implicit im2col of a channels-last
// image, so one kernel serves dense GEMM (a 1x1 "convolution" over M pixels of K channels) and
// KxK convolutions with any stride and padding. Nothing is materialised: each k-step reads
// 4 channels of one tap straight from the image.
//
// Each invocation owns TM rows x TN4 vec4 columns of C. Both operands are read through uniform
// texel buffers (RGBA32F, 4 values per fetch), the cheapest read on lavapipe, or storage buffers
// (the `ssbo` variant, shaders/read_path.glsl); the row operand
// is the same for the XC invocations that share rows, the column operand is per invocation.
// Tile shapes are specialization constants chosen per device (engine/ops/gemm.cpp).
//
// Row broadcast (BROADCAST_LANES = the subgroup size S, > 0): the S lanes of a subgroup share
// their TM rows, so lane j reads rows j, S + j, ... of each k-step and subgroupBroadcast hands
// each row to the others: TM / S row reads an invocation instead of TM. On lavapipe from Mesa 25,
// where every texel fetch is a call to a separately compiled function and a broadcast from a
// constant lane is one vector extract, that is most of a GEMM's time (docs/LAVAPIPE.md). Needs
// XC, the workgroup size and TM to be multiples of S (gemm_broadcast_lanes, engine/ops/gemm.cpp);
// the `nosubgroup` module, for devices without subgroup ballot, has no broadcast.
#extension GL_EXT_control_flow_attributes : require
#extension GL_GOOGLE_include_directive : require
#ifndef VKPOSE_NO_SUBGROUPS
#extension GL_KHR_shader_subgroup_ballot : require
#endif
#include "activation.glsl"
#include "read_path.glsl"

layout(local_size_x_id = 0) in;
layout(constant_id = 1) const int TM = 16;
layout(constant_id = 2) const int TN4 = 4;
layout(constant_id = 3) const int XC = 8;          // invocations along N per workgroup
layout(constant_id = 4) const int UNROLL = 2;      // k-steps per loop iteration
layout(constant_id = 5) const bool VEC_A = true;   // Cin, a_stride, a_offset multiples of 4
layout(constant_id = 6) const bool VEC_B = true;   // N and ldb multiples of 4
layout(constant_id = 7) const bool VEC_C = true;   // N, ldc and c_offset multiples of 4
// No tap of any output pixel falls into the zero padding (dense GEMM, unpadded convolutions):
// the row operand needs no validity mask, saving TM multiplies per k-step.
layout(constant_id = 8) const bool IN_BOUNDS = false;
// The epilogue (bias, activation, residual) is chosen by push constants, not specialization
// constants: every specialization is one more pipeline that lavapipe must optimise at start-up
// (docs/ARCHITECTURE.md, "Start-up"). GELU is the exception: lavapipe runs both sides of every
// `if` (masked), so a GELU reachable at run time cost every GEMM its erf and exp on each output.
layout(constant_id = 9) const bool GELU = false;  // the activation is GELU (p.act is then ignored)
// Row broadcast within subgroups of this size (0: off).
layout(constant_id = 10) const int BROADCAST_LANES = 0;
#ifdef VKPOSE_NO_SUBGROUPS
const bool BROADCAST = false;
#else
const bool BROADCAST = BROADCAST_LANES > 0;
#endif
// The rows an invocation reads.
const int OWN_ROWS = BROADCAST ? TM / (BROADCAST_LANES > 0 ? BROADCAST_LANES : 1) : TM;

READ_F32(0, a4);  // the image, RGBA32F view
READ_F32(1, a1);  // the same, R32F view (unaligned shapes)
READ_F32(2, b4);  // B [K, N], RGBA32F view
READ_F32(3, b1);  // the same, R32F view
layout(binding = 4) readonly buffer Bias { float bias[]; };
WRITE_F32(5, c);   // seen as vec4s (store4) and scalars (store1)
// The residual, read like A and B: lavapipe runs the epilogue's residual read on every GEMM
// (both sides of an `if` run, masked), and a texel fetch costs far less than 4 per-lane SSBO loads.
READ_F32(6, r4);  // RGBA32F view
READ_F32(7, r1);  // R32F view

layout(push_constant) uniform Params {
  int M, N, K;
  int cin;              // channels per tap; K = kh * kw * cin
  int h, w, ow;         // input image height/width, output width (M = oh * ow)
  int kh, kw, stride_y, stride_x, pad;
  int a_stride;         // elements between consecutive pixels of the image (>= cin)
  int a_offset;         // element offset of channel 0
  int ldb;
  int ldc, c_offset;    // C row stride and column offset: lets a GEMM write a channel slice
  int a_batch, b_batch, c_batch;  // element strides between the problems of a batch (z)
  float alpha;          // LeakyReLU slope
  int has_bias;         // C += bias[N]
  int act;              // ACT_* (activation.glsl)
  int has_residual;     // C += R [M, N], same layout as C
} p;

vec4 acc[TM * TN4];
// The rows this invocation reads: all TM, or with BROADCAST its lane's OWN_ROWS of them.
int row_base[OWN_ROWS];    // element index of channel 0 of the current tap, per row
float row_valid[OWN_ROWS]; // 0 where the tap falls into the zero padding
int row_y[OWN_ROWS], row_x[OWN_ROWS];
vec4 bk[4 * TN4];
int col0;

// Row m of this invocation's tile (without BROADCAST), or row lane + m * S (with it).
int read_row(int row0, int m) {
#ifdef VKPOSE_NO_SUBGROUPS
  return row0 + m;
#else
  return BROADCAST ? row0 + m * BROADCAST_LANES + int(gl_SubgroupInvocationID) : row0 + m;
#endif
}

vec4 load_a(int m, int ci) {
  int e = row_base[m] + ci;
  vec4 v;
  if (VEC_A) {
    v = load4(a4, e >> 2);
  } else {
    [[unroll]] for (int j = 0; j < 4; ++j) v[j] = ci + j < p.cin ? load1(a1, e + j) : 0.0;
  }
  return IN_BOUNDS ? v : v * row_valid[m];
}

int b_base;  // element offset of this batch entry's B

vec4 load_b(int k, int col) {
  k = min(k, p.K - 1);  // rows past K only meet zero A values; keep the read in bounds
  if (VEC_B) return load4(b4, (b_base + k * p.ldb + min(col, p.N - 4)) >> 2);  // columns past N: unused
  vec4 v;
  [[unroll]] for (int j = 0; j < 4; ++j) v[j] = load1(b1, b_base + k * p.ldb + min(col + j, p.N - 1));
  return v;
}

// acc row m += a (4 values of k) x the k-step's B.
void fma_row(int m, vec4 a) {
  [[unroll]] for (int n = 0; n < TN4; ++n) {
    vec4 s = acc[m * TN4 + n];
    s += a.x * bk[n];
    s += a.y * bk[TN4 + n];
    s += a.z * bk[2 * TN4 + n];
    s += a.w * bk[3 * TN4 + n];
    acc[m * TN4 + n] = s;
  }
}

#ifndef VKPOSE_NO_SUBGROUPS
// Tile row f * S + j is lane j's row f. A broadcast's lane must be a constant in SPIR-V 1.3,
// hence one line per lane, up to 16 (the conditions are specialization constants).
#define ROW_FROM_LANE(f, a, j) if (j < BROADCAST_LANES) fma_row(f * BROADCAST_LANES + j, subgroupBroadcast(a, j))
void broadcast_rows(vec4 a, int f) {
  ROW_FROM_LANE(f, a, 0); ROW_FROM_LANE(f, a, 1); ROW_FROM_LANE(f, a, 2); ROW_FROM_LANE(f, a, 3);
  ROW_FROM_LANE(f, a, 4); ROW_FROM_LANE(f, a, 5); ROW_FROM_LANE(f, a, 6); ROW_FROM_LANE(f, a, 7);
  ROW_FROM_LANE(f, a, 8); ROW_FROM_LANE(f, a, 9); ROW_FROM_LANE(f, a, 10); ROW_FROM_LANE(f, a, 11);
  ROW_FROM_LANE(f, a, 12); ROW_FROM_LANE(f, a, 13); ROW_FROM_LANE(f, a, 14); ROW_FROM_LANE(f, a, 15);
}
#endif

void k_step(int kb, int ci) {
  [[unroll]] for (int j = 0; j < 4; ++j)
    [[unroll]] for (int n = 0; n < TN4; ++n) bk[j * TN4 + n] = load_b(kb + ci + j, col0 + 4 * n);
  [[unroll]] for (int m = 0; m < OWN_ROWS; ++m) {
#ifndef VKPOSE_NO_SUBGROUPS
    if (BROADCAST) {
      broadcast_rows(load_a(m, ci), m);
      continue;
    }
#endif
    fma_row(m, load_a(m, ci));
  }
}

void main() {
  const int yc = int(gl_WorkGroupSize.x) / XC;
#ifdef VKPOSE_NO_SUBGROUPS
  const int lid = int(gl_LocalInvocationID.x);
#else
  // With BROADCAST an invocation's place follows its subgroup, so that a subgroup's lanes share
  // their rows whichever invocations the device puts in it.
  const int lid = BROADCAST ? int(gl_SubgroupID * gl_SubgroupSize + gl_SubgroupInvocationID) : int(gl_LocalInvocationID.x);
#endif
  const int row0 = (int(gl_WorkGroupID.y) * yc + lid / XC) * TM;
  col0 = (int(gl_WorkGroupID.x) * XC + lid % XC) * TN4 * 4;
  // A subgroup's rows are the same for all its lanes: with BROADCAST, lanes past N stay to hand
  // on their rows (their reads are clamped, their stores skipped).
  if (row0 >= p.M || (!BROADCAST && col0 >= p.N)) return;
  const int batch = int(gl_WorkGroupID.z);
  const int a_base = p.a_offset + batch * p.a_batch;
  const int c_base = p.c_offset + batch * p.c_batch;
  b_base = batch * p.b_batch;

  [[unroll]] for (int m = 0; m < OWN_ROWS; ++m) {
    int r = min(read_row(row0, m), p.M - 1);  // rows past M compute a copy of the last row, never stored
    row_y[m] = (r / p.ow) * p.stride_y - p.pad;
    row_x[m] = (r % p.ow) * p.stride_x - p.pad;
  }
  [[unroll]] for (int i = 0; i < TM * TN4; ++i) acc[i] = vec4(0.0);

  const int cin4 = (p.cin + 3) / 4;
  for (int ky = 0; ky < p.kh; ++ky) {
    for (int kx = 0; kx < p.kw; ++kx) {
      [[unroll]] for (int m = 0; m < OWN_ROWS; ++m) {
        int y = row_y[m] + ky, x = row_x[m] + kx;
        if (IN_BOUNDS) {
          row_base[m] = a_base + (y * p.w + x) * p.a_stride;
        } else {
          bool inside = y >= 0 && y < p.h && x >= 0 && x < p.w;
          row_valid[m] = inside ? 1.0 : 0.0;
          row_base[m] = a_base + (clamp(y, 0, p.h - 1) * p.w + clamp(x, 0, p.w - 1)) * p.a_stride;
        }
      }
      const int kb = (ky * p.kw + kx) * p.cin;
      int c = 0;
      for (; c + UNROLL <= cin4; c += UNROLL)
        [[unroll]] for (int u = 0; u < UNROLL; ++u) k_step(kb, 4 * (c + u));
      for (; c < cin4; ++c) k_step(kb, 4 * c);
    }
  }

  vec4 bias_v[TN4];  // loaded once per column, not per row (SSBO loads are per-lane loops)
  [[unroll]] for (int n = 0; n < TN4; ++n)
    [[unroll]] for (int j = 0; j < 4; ++j) bias_v[n][j] = p.has_bias != 0 ? bias[min(col0 + 4 * n + j, p.N - 1)] : 0.0;
  [[unroll]] for (int m = 0; m < TM; ++m) {
    const int r = row0 + m;
    if (r >= p.M) break;
    [[unroll]] for (int n = 0; n < TN4; ++n) {
      const int col = col0 + 4 * n;
      if (col >= p.N) break;
      vec4 v = acc[m * TN4 + n];
      if (p.has_bias != 0) v += bias_v[n];
      v = GELU ? activate(v, ACT_GELU, 0.0) : activate_piecewise_linear(v, p.act, p.alpha);
      if (p.has_residual != 0) {
        const int re = batch * p.c_batch + r * p.N;
        vec4 rv;
        if (VEC_C) {
          rv = load4(r4, (re + col) >> 2);
        } else {
          [[unroll]] for (int j = 0; j < 4; ++j) rv[j] = load1(r1, re + min(col + j, p.N - 1));
        }
        v += rv;
      }
      const int e = c_base + r * p.ldc + col;
      if (VEC_C) {
        store4(c, e >> 2, v);
      } else {
        [[unroll]] for (int j = 0; j < 4; ++j)
          if (col + j < p.N) store1(c, e + j, v[j]);
      }
    }
  }
}
