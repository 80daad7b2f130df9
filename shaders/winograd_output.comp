#version 450
// vkpose-variants: ssbo f16
// Winograd F(4x4, 3x3) output transform: the batched GEMM's 36 products M[p][tile][C] of a band
// of tile rows become the 4x4 output tile Y = A^T m A, plus bias, activation and an optional
// residual, written into y [h, w, C] (cropped at the image edge).
#extension GL_EXT_control_flow_attributes : require
#extension GL_GOOGLE_include_directive : require
#include "activation.glsl"
#include "grid.glsl"
#include "winograd.glsl"
#include "read_path.glsl"

layout(local_size_x_id = 0) in;
layout(constant_id = 1) const int ACT = ACT_NONE;
layout(constant_id = 2) const bool HAS_RESIDUAL = false;
layout(constant_id = 3) const bool HAS_BIAS = false;

READ_F32(0, m4);  // [36, band_tiles, C] RGBA32F
layout(binding = 1) readonly buffer Bias { vec4 bias[]; };
BUFFER_F32(2, residual);  // [h, w, C]
WRITE_F32(3, y);         // [h, w, C]

layout(push_constant) uniform Params {
  int h, w, c4;
  int tiles_x, tile_row0, band_tiles;
  float alpha;
} p;

void main() {
  const int g = flat_invocation_index();
  const int t = g / p.c4, c = g % p.c4;
  if (t >= p.band_tiles) return;
  vec4 m[36];
  [[unroll]] for (int i = 0; i < 36; ++i) m[i] = load4(m4, (i * p.band_tiles + t) * p.c4 + c);
  vec4 col[6], r[4], tmp[24];
  [[unroll]] for (int j = 0; j < 6; ++j) {  // A^T m: 6x6 -> 4x6
    [[unroll]] for (int i = 0; i < 6; ++i) col[i] = m[i * 6 + j];
    winograd_at(col, r);
    [[unroll]] for (int i = 0; i < 4; ++i) tmp[i * 6 + j] = r[i];
  }
  const vec4 b = HAS_BIAS ? bias[c] : vec4(0.0);
  const int y0 = (p.tile_row0 + t / p.tiles_x) * 4, x0 = (t % p.tiles_x) * 4;
  [[unroll]] for (int i = 0; i < 4; ++i) {  // (A^T m) A: 4x6 -> 4x4
    [[unroll]] for (int j = 0; j < 6; ++j) col[j] = tmp[i * 6 + j];
    winograd_at(col, r);
    [[unroll]] for (int j = 0; j < 4; ++j) {
      int yy = y0 + i, xx = x0 + j;
      if (yy >= p.h || xx >= p.w) continue;
      int e = (yy * p.w + xx) * p.c4 + c;
      vec4 v = activate(r[j] + b, ACT, p.alpha);
      if (HAS_RESIDUAL) v += bload4(residual, e);
      store4(y, e, v);
    }
  }
}
