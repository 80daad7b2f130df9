#version 450
// vkpose-variants: ssbo f16
// LayerNorm over the last (channel) dimension of a [rows, C] tensor, one row per invocation:
// two passes (mean, then centred variance) as PyTorch does, biased variance, then affine.
// Every read goes through a uniform texel buffer, lavapipe's cheapest read path (or a storage
// buffer in the `ssbo` variant): with VEC (C and the row strides multiples of 4) 4 channels per
// RGBA32F fetch and vec4 stores, else one channel per R32F fetch. Loops step UNROLL fetches at a
// time (lavapipe blends every loop-carried value with the exec mask once per trip).
#extension GL_EXT_control_flow_attributes : require
#extension GL_GOOGLE_include_directive : require
#include "grid.glsl"
#include "read_path.glsl"
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const bool VEC = true;
layout(constant_id = 2) const int UNROLL = 4;

READ_F32(0, x);  // RGBA32F view with VEC, else R32F
READ_F32(1, gamma);
READ_F32(2, beta);
WRITE_F32(3, y4);
WRITE_F32(4, y1);  // the same buffer as y4

layout(push_constant) uniform Params {
  int rows, channels;
  int in_stride, out_stride;  // elements between rows
  float eps;
} p;

const vec4 lanes = VEC ? vec4(1.0) : vec4(1.0, 0.0, 0.0, 0.0);  // channels a fetch holds

// One fetch: 4 channels with VEC, else one (the other lanes 0).
#define fetch(name, i) (VEC ? load4(name, i) : vec4(load1(name, i), 0.0, 0.0, 0.0))

vec4 load_x(int i) { return fetch(x, i) * lanes; }

void main() {
  const int r = flat_invocation_index();
  if (r >= p.rows) return;
  const int per = VEC ? 4 : 1;
  const int n = p.channels / per;  // fetches per row
  const int xi = r * (p.in_stride / per), yi = r * (p.out_stride / per);
  const int n_main = n - n % UNROLL;

  vec4 sum = vec4(0.0);
  for (int i = 0; i < n_main; i += UNROLL)
    [[unroll]] for (int u = 0; u < UNROLL; ++u) sum += load_x(xi + i + u);
  for (int i = n_main; i < n; ++i) sum += load_x(xi + i);
  const float mean = dot(sum, vec4(1.0)) / float(p.channels);

  vec4 sq = vec4(0.0);
  for (int i = 0; i < n_main; i += UNROLL)
    [[unroll]] for (int u = 0; u < UNROLL; ++u) {
      vec4 d = (load_x(xi + i + u) - mean) * lanes;
      sq += d * d;
    }
  for (int i = n_main; i < n; ++i) {
    vec4 d = (load_x(xi + i) - mean) * lanes;
    sq += d * d;
  }
  const float inv = inversesqrt(dot(sq, vec4(1.0)) / float(p.channels) + p.eps);

  for (int i = 0; i < n; ++i) {
    vec4 v = (fetch(x, xi + i) - mean) * inv * fetch(gamma, i) + fetch(beta, i);
    if (VEC) store4(y4, yi + i, v);
    else store1(y1, yi + i, v.x);
  }
}
