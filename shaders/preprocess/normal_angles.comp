#version 450
// vkpose-variants: ssbo nosubgroup
// The per-channel 3x3 median that ends normalSpeed (replicate border; normalSpeed depth_normal, github.com/hfutcgncas/normalSpeed), then the
// normal-angle degrees of swin_de_pose/datasets/linemod/create_angle_npy.py::pseudo_nrm_angle (official):
//   invalid = n0 + n1 + n2 == 0;  v = n (+1 if invalid) clamped to ±1 within 1e-6;
//   a = acos(v) · 180 / π (+360 if invalid)
// and, for the per-image scaling, each channel's min and max over its valid pixels (a < 255
// once 360 reads as 255), reduced per subgroup and merged with atomics into range[6]:
// range[c] = max bits(a), range[3 + c] = max (0x7F800000 − bits(a)), i.e. the min (angles are
// >= 0, so their bit patterns are ordered; the buffer starts zeroed: 0 = no valid pixel).
// The `nosubgroup` variant (VKPOSE_NO_SUBGROUPS) reduces per workgroup in shared memory instead.
#extension GL_EXT_control_flow_attributes : require
#extension GL_GOOGLE_include_directive : require
#ifndef VKPOSE_NO_SUBGROUPS
#extension GL_KHR_shader_subgroup_arithmetic : require
#extension GL_KHR_shader_subgroup_basic : require
#endif
#include "preprocess/exact_div.glsl"
#include "preprocess/acos.glsl"
#include "grid.glsl"
#include "read_path.glsl"

layout(local_size_x_id = 0) in;

READ_F32(0, raw);  // [H*W] vec4 normals before the median
layout(binding = 1) writeonly buffer Normals { float nrm[]; };   // [H*W*3]
layout(binding = 2) writeonly buffer Angles { float ang[]; };    // [H*W*3]
layout(binding = 3) buffer Range { uint range[]; };              // [6], zeroed before

layout(push_constant) uniform Params {
  int h, w;
} p;

#ifdef VKPOSE_NO_SUBGROUPS
shared uvec3 hi_part[gl_WorkGroupSize.x], lo_part[gl_WorkGroupSize.x];
#endif

#define SORT2(a, b) { vec4 t = min(a, b); b = max(a, b); a = t; }

vec4 median9(vec4 v[9]) {  // the classic 19-exchange network; v[4] ends up the median
  SORT2(v[1], v[2]); SORT2(v[4], v[5]); SORT2(v[7], v[8]);
  SORT2(v[0], v[1]); SORT2(v[3], v[4]); SORT2(v[6], v[7]);
  SORT2(v[1], v[2]); SORT2(v[4], v[5]); SORT2(v[7], v[8]);
  SORT2(v[0], v[3]); SORT2(v[5], v[8]); SORT2(v[4], v[7]);
  SORT2(v[3], v[6]); SORT2(v[1], v[4]); SORT2(v[2], v[5]);
  SORT2(v[4], v[7]); SORT2(v[4], v[2]); SORT2(v[6], v[4]);
  SORT2(v[4], v[2]);
  return v[4];
}

void main() {
  const int idx = flat_invocation_index();
  uvec3 hi = uvec3(0u), lo = uvec3(0u);
  if (idx < p.h * p.w) {
    const int y = idx / p.w, x = idx - y * p.w;
    vec4 v[9];
    [[unroll]] for (int k = 0; k < 9; ++k) {
      const int yy = clamp(y + k / 3 - 1, 0, p.h - 1), xx = clamp(x + k % 3 - 1, 0, p.w - 1);
      v[k] = load4(raw, yy * p.w + xx);
    }
    const vec3 n = median9(v).xyz;
    precise float sum = n.x + n.y + n.z;
    const bool invalid = sum == 0.0;
    [[unroll]] for (int c = 0; c < 3; ++c) {
      precise float t = n[c] + (invalid ? 1.0 : 0.0);
      t = t > uintBitsToFloat(0x3F7FFFEFu) ? 1.0 : t;   // float32(1) - float32(1e-6), bit-exact
      t = t < uintBitsToFloat(0xBF7FFFEFu) ? -1.0 : t;
      precise float a = div_rn(acos_f32(t) * 180.0, 3.14159274101257324);  // float32(pi)
      a += invalid ? 360.0 : 0.0;
      nrm[idx * 3 + c] = n[c];
      ang[idx * 3 + c] = a;
      if (a < 255.0) {  // 360 reads as 255 there and is invalid; so is anything above 255
        hi[c] = floatBitsToUint(a);
        lo[c] = 0x7F800000u - floatBitsToUint(a);
      }
    }
  }
#ifdef VKPOSE_NO_SUBGROUPS
  // Tree reduction over the workgroup (any size: partners past the end are skipped).
  const int L = int(gl_WorkGroupSize.x), t = int(gl_LocalInvocationID.x);
  hi_part[t] = hi;
  lo_part[t] = lo;
  barrier();
  for (int d = 1; d < L; d *= 2) {
    if (t % (2 * d) == 0 && t + d < L) {
      hi_part[t] = max(hi_part[t], hi_part[t + d]);
      lo_part[t] = max(lo_part[t], lo_part[t + d]);
    }
    barrier();
  }
  hi = hi_part[0];
  lo = lo_part[0];
  if (t == 0) {
#else
  hi = subgroupMax(hi);
  lo = subgroupMax(lo);
  if (subgroupElect()) {
#endif
    [[unroll]] for (int c = 0; c < 3; ++c) {
      if (hi[c] != 0u || lo[c] != 0u) {
        atomicMax(range[c], hi[c]);
        atomicMax(range[3 + c], lo[c]);
      }
    }
  }
}
