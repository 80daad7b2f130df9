#version 450
// The 9 point channels at the chosen pixels (official swin_de_pose/datasets/linemod/linemod_dataset.py Dataset.dpt_2_pcld and get_item's cld_angle_nrm), [N, 9] channels-last: xyz (m,
// back-projected on the host in float64 exactly as the official code, back_projection.h), the
// image codes (angle codes 0..255, or RGB for colour models) and the median-blurred normal.
// xyz is also written alone as [N, 3] (level 0 of the point branch) and as [N, 4].
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
#include "grid.glsl"

layout(local_size_x_id = 0) in;

layout(binding = 0) readonly buffer Xyz { float xyz_in[]; };     // [N*3] metres
layout(binding = 1) readonly buffer Image { float img[]; };      // [H*W*3]
layout(binding = 2) readonly buffer Normals { float nrm[]; };    // [H*W*3]
layout(binding = 3) readonly buffer Choose { int choose[]; };    // [N] pixel = row * W + col
layout(binding = 4) writeonly buffer Cloud { float cld[]; };     // [N*9]
layout(binding = 5) writeonly buffer Xyz3 { float xyz[]; };      // [N*3]
layout(binding = 6) writeonly buffer Xyz4 { vec4 xyz4[]; };      // [N] (x, y, z, 0): texel-friendly copy

layout(push_constant) uniform Params {
  int n, pixels;
} p;

void main() {
  const int i = flat_invocation_index();
  if (i >= p.n) return;
  const int pix = clamp(choose[i], 0, p.pixels - 1);  // the host validates the indices
  const vec3 q = vec3(xyz_in[i * 3], xyz_in[i * 3 + 1], xyz_in[i * 3 + 2]);
  [[unroll]] for (int c = 0; c < 3; ++c) {
    cld[i * 9 + c] = q[c];
    cld[i * 9 + 3 + c] = img[pix * 3 + c];
    cld[i * 9 + 6 + c] = nrm[pix * 3 + c];
    xyz[i * 3 + c] = q[c];
  }
  xyz4[i] = vec4(q, 0.0);
}
