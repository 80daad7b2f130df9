#version 450
// The 9 point channels at the chosen pixels (spec §3.1, §3.3), [N, 9] channels-last:
//   xyz (m) = ((u − cx)·z / fx, (v − cy)·z / fy, z), z = depth / cam_scale, 0 where z <= 1e-8;
//   the angle-image codes (0..255) and the median-blurred normal.
// xyz is also written alone as [N, 3] (level 0 of the point branch) and as [N, 4]. The reference
// back-projects in float64; this is float32 with exact divisions (within 2 ulp of it).
#extension GL_EXT_control_flow_attributes : require
#extension GL_GOOGLE_include_directive : require
#include "preprocess/exact_div.glsl"

layout(local_size_x_id = 0) in;

layout(binding = 0) readonly buffer Depth { float depth[]; };    // [H*W] raw units
layout(binding = 1) readonly buffer Camera { float cam[]; };     // fx, fy, cx, cy
layout(binding = 2) readonly buffer Image { float img[]; };      // [H*W*3] angle codes
layout(binding = 3) readonly buffer Normals { float nrm[]; };    // [H*W*3]
layout(binding = 4) readonly buffer Choose { int choose[]; };    // [N] pixel = row * W + col
layout(binding = 5) writeonly buffer Cloud { float cld[]; };     // [N*9]
layout(binding = 6) writeonly buffer Xyz { float xyz[]; };       // [N*3]
layout(binding = 7) writeonly buffer Xyz4 { vec4 xyz4[]; };     // [N] (x, y, z, 0): texel-friendly copy

layout(push_constant) uniform Params {
  int n, h, w;
  float cam_scale;  // raw depth units per metre
} p;

void main() {
  const int i = int(gl_GlobalInvocationID.x);
  if (i >= p.n) return;
  const int pix = clamp(choose[i], 0, p.h * p.w - 1);  // the host validates the indices
  const int v = pix / p.w, u = pix - v * p.w;
  const float z = div_rn(depth[pix], p.cam_scale);
  vec3 q = vec3(0.0);
  if (z > 1e-8) {
    precise float px = (float(u) - cam[2]) * z, py = (float(v) - cam[3]) * z;
    q = vec3(div_rn(px, cam[0]), div_rn(py, cam[1]), z);
  }
  [[unroll]] for (int c = 0; c < 3; ++c) {
    cld[i * 9 + c] = q[c];
    cld[i * 9 + 3 + c] = img[pix * 3 + c];
    cld[i * 9 + 6 + c] = nrm[pix * 3 + c];
    xyz[i * 3 + c] = q[c];
  }
  xyz4[i] = vec4(q, 0.0);
}
