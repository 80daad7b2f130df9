#version 450
// vkpose-variants: ssbo f16
// Softmax over the last dimension of a [rows, C] tensor, one row per invocation, max-subtracted.
// Reads go through a uniform texel buffer (lavapipe's cheapest read path; a storage buffer in the
// `ssbo` variant): with VEC (C a multiple of 4) 4 values per RGBA32F fetch and vec4 stores, else
// one per R32F fetch.
#extension GL_EXT_control_flow_attributes : require
#extension GL_GOOGLE_include_directive : require
#include "grid.glsl"
#include "read_path.glsl"
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const bool VEC = true;
layout(constant_id = 2) const int UNROLL = 4;  // fetches per loop trip

READ_F32(0, x);  // RGBA32F view with VEC, else R32F
WRITE_F32(1, y4);
WRITE_F32(2, y1);  // the same buffer as y4

layout(push_constant) uniform Params {
  int rows, channels;
} p;

// One fetch: 4 values with VEC, else one (the other lanes 0).
vec4 fetch_x(int i) { return VEC ? load4(x, i) : vec4(load1(x, i), 0.0, 0.0, 0.0); }

// A fetch with the channels it does not hold set to v0.
vec4 load_x(int i, float v0) {
  vec4 v = fetch_x(i);
  return VEC ? v : vec4(v.x, v0, v0, v0);
}

const vec4 lanes = VEC ? vec4(1.0) : vec4(1.0, 0.0, 0.0, 0.0);  // values a fetch holds

float hmax(vec4 v) { return max(max(v.x, v.y), max(v.z, v.w)); }

void main() {
  const int r = flat_invocation_index();
  if (r >= p.rows) return;
  const int n = VEC ? p.channels / 4 : p.channels;  // fetches per row
  const int base = r * n;
  const int n_main = n - n % UNROLL;

  vec4 mx = vec4(fetch_x(base).x);
  for (int i = 0; i < n_main; i += UNROLL)
    [[unroll]] for (int u = 0; u < UNROLL; ++u) mx = max(mx, load_x(base + i + u, mx.x));
  for (int i = n_main; i < n; ++i) mx = max(mx, load_x(base + i, mx.x));
  const float m = hmax(mx);

  vec4 sum = vec4(0.0);
  for (int i = 0; i < n_main; i += UNROLL)
    [[unroll]] for (int u = 0; u < UNROLL; ++u) sum += exp(fetch_x(base + i + u) - m) * lanes;
  for (int i = n_main; i < n; ++i) sum += exp(fetch_x(base + i) - m) * lanes;
  const float inv = 1.0 / dot(sum, vec4(1.0));

  for (int i = 0; i < n; ++i) {
    vec4 v = exp(fetch_x(base + i) - m) * inv;
    if (VEC) store4(y4, base + i, v);
    else store1(y1, base + i, v.x);
  }
}
