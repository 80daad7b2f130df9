#version 450
// vkpose-variants: ssbo f16
// Relative position encoding of neighbourhoods. For query point r (p = xyz[r]) and its k-th
// neighbour q = xyz[idx[r, k]]:  out[r, k, :] = [ |p - q|, p - q, p, q ]  (10 channels).
// One (r, k) pair per invocation. Indices are clamped into [0, points).
#extension GL_EXT_control_flow_attributes : require
#extension GL_GOOGLE_include_directive : require
#include "grid.glsl"
#include "read_path.glsl"

layout(local_size_x_id = 0) in;

READ_F32(0, xyz);  // [points, 3], R32F
READ_I32(1, idx);  // [rows, K], R32I
WRITE_F32(2, o);

layout(push_constant) uniform Params {
  int pairs, K, points;
} p;

vec3 point(int i) { return vec3(load1(xyz, 3 * i), load1(xyz, 3 * i + 1), load1(xyz, 3 * i + 2)); }

void main() {
  const int pr = flat_invocation_index();
  if (pr >= p.pairs) return;
  const vec3 a = point(pr / p.K);
  const vec3 b = point(clamp(iload1(idx, pr), 0, p.points - 1));
  const vec3 d = a - b;
  const int e = pr * 10;
  const float v[10] = {sqrt(d.x * d.x + d.y * d.y + d.z * d.z), d.x, d.y, d.z, a.x, a.y, a.z, b.x, b.y, b.z};
  [[unroll]] for (int j = 0; j < 10; ++j) store1(o, e + j, v[j]);
}
