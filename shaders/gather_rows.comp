#version 450
// vkpose-variants: ssbo f16
// out[r, col0 + c] = max over k < K of x[idx[r * K + k], c]   (c < C)
// K = 1 is a plain row gather, INDEXED = false a plain copy of row r (idx[r] = r). The output
// may be wider than C (ldo columns), so the parts of a channel concatenation write side by side.
// Rows are read through uniform texel buffers (the fast read on lavapipe) or storage buffers (the
// `ssbo` variant), VEC4S vec4 of one
// row per invocation, unrolled. Indices are clamped into [0, src_rows), so a bad index reads a
// wrong row, never out of bounds.
#extension GL_EXT_control_flow_attributes : require
#extension GL_GOOGLE_include_directive : require
#include "grid.glsl"
#include "read_path.glsl"

layout(local_size_x_id = 0) in;
layout(constant_id = 1) const int K = 1;
layout(constant_id = 2) const bool INDEXED = true;
layout(constant_id = 3) const bool VEC4 = true;  // C, ldo and col0 multiples of 4
layout(constant_id = 4) const int VEC4S = 4;     // vec4 columns per invocation

READ_F32(0, x4);   // x [src_rows, C], RGBA32F view
READ_F32(1, x1);   // the same, R32F view
READ_I32(2, idx);  // [rows * K], R32I (unread when !INDEXED)
WRITE_F32(3, o4);
WRITE_F32(4, o1);  // the same buffer as o4

layout(push_constant) uniform Params {
  int rows, channels, src_rows, ldo, col0;
} p;

vec4 load(int row, int c) {
  if (VEC4) return load4(x4, (row * p.channels + c) >> 2);
  vec4 v;
  [[unroll]] for (int j = 0; j < 4; ++j) v[j] = load1(x1, row * p.channels + min(c + j, p.channels - 1));
  return v;
}

void main() {
  const int c4s = (p.channels + 3) / 4;
  const int chunks = (c4s + VEC4S - 1) / VEC4S;
  const int g = flat_invocation_index();
  const int r = g / chunks;
  if (r >= p.rows) return;
  const int cbase = (g % chunks) * VEC4S * 4;

  int src[K];
  [[unroll]] for (int k = 0; k < K; ++k)
    src[k] = INDEXED ? clamp(iload1(idx, r * K + k), 0, p.src_rows - 1) : r;

  [[unroll]] for (int v = 0; v < VEC4S; ++v) {
    const int c = cbase + 4 * v;
    if (c >= p.channels) break;
    vec4 m = load(src[0], c);
    [[unroll]] for (int k = 1; k < K; ++k) m = max(m, load(src[k], c));
    const int e = r * p.ldo + p.col0 + c;
    if (VEC4) {
      store4(o4, e >> 2, m);
    } else {
      [[unroll]] for (int j = 0; j < 4; ++j)
        if (c + j < p.channels) store1(o1, e + j, m[j]);
    }
  }
}
