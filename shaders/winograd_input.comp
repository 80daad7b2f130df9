#version 450
// vkpose-variants: ssbo f16
// Winograd F(4x4, 3x3) input transform of a channels-last image x [h, w, C] (3x3 conv, stride 1,
// zero padding 1): for each 4x4 output tile of a band of tile rows, the 6x6 input patch d
// becomes V = B^T d B, stored as 36 matrices V[p][tile][C] that a batched GEMM multiplies by
// the transformed weights. One vec4 of channels of one tile per invocation.
#extension GL_EXT_control_flow_attributes : require
#extension GL_GOOGLE_include_directive : require
#include "grid.glsl"
#include "winograd.glsl"
#include "read_path.glsl"

layout(local_size_x_id = 0) in;

READ_F32(0, x4);  // [h, w, C] RGBA32F (C % 4 == 0)
WRITE_F32(1, v);  // [36, band_tiles, C]

layout(push_constant) uniform Params {
  int h, w, c4;
  int tiles_x, tile_row0, band_tiles;
} p;

void main() {
  const int g = flat_invocation_index();
  const int t = g / p.c4, c = g % p.c4;
  if (t >= p.band_tiles) return;
  const int y0 = (p.tile_row0 + t / p.tiles_x) * 4 - 1, x0 = (t % p.tiles_x) * 4 - 1;
  vec4 d[36];
  [[unroll]] for (int i = 0; i < 6; ++i)
    [[unroll]] for (int j = 0; j < 6; ++j) {
      int y = y0 + i, xx = x0 + j;
      bool inside = y >= 0 && y < p.h && xx >= 0 && xx < p.w;
      d[i * 6 + j] = inside ? load4(x4, (y * p.w + xx) * p.c4 + c) : vec4(0.0);
    }
  vec4 col[6], r[6];
  [[unroll]] for (int j = 0; j < 6; ++j) {  // B^T d, column by column
    [[unroll]] for (int i = 0; i < 6; ++i) col[i] = d[i * 6 + j];
    winograd_bt(col, r);
    [[unroll]] for (int i = 0; i < 6; ++i) d[i * 6 + j] = r[i];
  }
  [[unroll]] for (int i = 0; i < 6; ++i) {  // (B^T d) B, row by row
    [[unroll]] for (int j = 0; j < 6; ++j) col[j] = d[i * 6 + j];
    winograd_bt(col, r);
    [[unroll]] for (int j = 0; j < 6; ++j) store4(v, ((i * 6 + j) * p.band_tiles + t) * p.c4 + c, r[j]);
  }
}
