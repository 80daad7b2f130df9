#version 450
// vkpose-variants: ssbo f16
// Softmax-weighted pooling over K neighbours, independently per row and channel:
//   y[r, c] = sum_k x[r, k, c] * exp(s[r, k, c] - m) / sum_k exp(s[r, k, c] - m),  m = max_k s[r, k, c]
// One row and 4 channels per invocation, K unrolled (the weights stay in registers).
#extension GL_EXT_control_flow_attributes : require
#extension GL_GOOGLE_include_directive : require
#include "grid.glsl"
#include "read_path.glsl"

layout(local_size_x_id = 0) in;
layout(constant_id = 1) const int K = 16;
layout(constant_id = 2) const bool VEC4 = true;  // C multiple of 4

READ_F32(0, x4);  // x [rows, K, C], RGBA32F view
READ_F32(1, x1);  // the same, R32F view
READ_F32(2, s4);  // scores [rows, K, C]
READ_F32(3, s1);
WRITE_F32(4, y4);
WRITE_F32(5, y1);  // the same buffer as y4

layout(push_constant) uniform Params {
  int rows, channels;
} p;

vec4 load(bool scores, int e, int c) {
  if (VEC4) return scores ? load4(s4, e >> 2) : load4(x4, e >> 2);
  vec4 v;
  [[unroll]] for (int j = 0; j < 4; ++j) {
    int i = e + min(j, p.channels - 1 - c);
    v[j] = scores ? load1(s1, i) : load1(x1, i);
  }
  return v;
}

void main() {
  const int c4s = (p.channels + 3) / 4;
  const int g = flat_invocation_index();
  const int r = g / c4s;
  if (r >= p.rows) return;
  const int c = (g % c4s) * 4;
  const int base = r * K * p.channels + c;

  vec4 w[K];
  vec4 m = vec4(-3.402823466e38);
  [[unroll]] for (int k = 0; k < K; ++k) {
    w[k] = load(true, base + k * p.channels, c);
    m = max(m, w[k]);
  }
  vec4 sum = vec4(0.0), acc = vec4(0.0);
  [[unroll]] for (int k = 0; k < K; ++k) {
    vec4 e = exp(w[k] - m);
    sum += e;
    acc += e * load(false, base + k * p.channels, c);
  }
  const vec4 y = acc / sum;
  const int o = r * p.channels + c;
  if (VEC4) {
    store4(y4, o >> 2, y);
  } else {
    [[unroll]] for (int j = 0; j < 4; ++j)
      if (c + j < p.channels) store1(y1, o + j, y[j]);
  }
}
