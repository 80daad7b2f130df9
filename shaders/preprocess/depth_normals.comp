#version 450
// vkpose-variants: ssbo
// normalSpeed depthNormals before its median (normalSpeed's depth_normal, github.com/hfutcgncas/normalSpeed, as Dataset.get_item of the official swin_de_pose/datasets/linemod/linemod_dataset.py calls it; weights_converter/reference/preprocess.py depth_normal): per pixel, an integer least-squares
// plane fit over the 8 neighbours at offset R whose depth differs by less than DIFF mm, then
// n = (fx·ddx, fy·ddy, −det·d) / |n|. Pixels with d >= DIST mm, a singular fit and the border
// (R px top/left, R+1 px bottom/right) are 0. All sums fit in 32 bits: |Δ| < DIFF ≤ 2^10,
// d < DIST ≤ 2^16, so |det·d| < 2^31 for R <= 8 (checked on the host).
// One pixel per invocation; depth through a texel buffer (the fast read on lavapipe) or a storage
// buffer (the `ssbo` variant).
#extension GL_EXT_control_flow_attributes : require
#extension GL_GOOGLE_include_directive : require
#include "grid.glsl"
#include "preprocess/exact_div.glsl"
#include "read_path.glsl"

layout(local_size_x_id = 0) in;
layout(constant_id = 1) const int R = 5;

READ_F32(0, depth);  // f32 [H*W], raw units
layout(binding = 1) readonly buffer Camera { float cam[]; };  // fx, fy, cx, cy (float32)
layout(binding = 2) writeonly buffer Normals { vec4 nrm[]; };  // [H*W] (x, y, z, 0)

layout(push_constant) uniform Params {
  int h, w;
  int dist_thr, diff_thr;  // mm
  float mm_div;            // raw units per mm (1 for linemod, 10 for ycb)
} p;

// The uint16 depth normalSpeed sees: numpy's astype(uint16) of (raw / mm_div), i.e. an int32
// conversion (truncation) keeping the low 16 bits.
int depth_mm(int x, int y) {
  float f = load1(depth, y * p.w + x);
  if (p.mm_div != 1.0) f = div_rn(f, p.mm_div);
  return int(f) & 0xFFFF;
}

void main() {
  const int idx = flat_invocation_index();
  if (idx >= p.h * p.w) return;
  const int y = idx / p.w, x = idx - y * p.w;
  vec4 n = vec4(0.0);
  if (y >= R && y < p.h - R - 1 && x >= R && x < p.w - R - 1) {
    const int d = depth_mm(x, y);
    if (d < p.dist_thr) {
      int a00 = 0, a01 = 0, a11 = 0, b0 = 0, b1 = 0;
      [[unroll]] for (int k = 0; k < 9; ++k) {
        if (k == 4) continue;
        const int i = (k % 3 - 1) * R, j = (k / 3 - 1) * R;  // i: column offset, j: row offset
        const int delta = depth_mm(x + i, y + j) - d;
        if (abs(delta) < p.diff_thr) {
          a00 += i * i;
          a01 += i * j;
          a11 += j * j;
          b0 += i * delta;
          b1 += j * delta;
        }
      }
      const int det = a00 * a11 - a01 * a01;
      const int ddx = a11 * b0 - a01 * b1, ddy = a00 * b1 - a01 * b0;
      precise float nx = cam[0] * float(ddx), ny = cam[1] * float(ddy), nz = float(-det * d);
      precise float s = sqrt(nx * nx + ny * ny + nz * nz);
      if (s > 0.0) {
        const float inv = div_rn(1.0, s);
        precise vec3 v = vec3(nx, ny, nz) * inv;
        n = vec4(v, 0.0);
      }
    }
  }
  nrm[idx] = n;
}
