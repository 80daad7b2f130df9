#version 450
// scale_pseudo + uint8 cast (official swin_de_pose/datasets/linemod/linemod_dataset.py Dataset.scale_pseudo, Dataset.get_item), per image and channel: a = 255 where a == 360; valid
// a < 255 maps to uint8((a − lo) · float32(254 / (hi − lo))), anything else to uint8(a) (255, or
// numpy's int32-then-low-byte cast for the practically unseen a > 255). Output: the codes as
// floats, [H, W, 3] channels-last — the Swin input.
// MODE 0: one invocation turns range[6] (normal_angles.comp) into scale[6] = (lo[3], factor[3]).
//   A constant channel (hi == lo) gets factor 0, so its valid pixels map to 0 — what numpy's cast
//   of the official 0·inf = NaN gives on x86; a channel without valid pixels is never scaled.
// MODE 1: the per-element mapping.
#extension GL_EXT_control_flow_attributes : require
#extension GL_GOOGLE_include_directive : require
#include "grid.glsl"
#include "preprocess/exact_div.glsl"

layout(local_size_x_id = 0) in;
layout(constant_id = 1) const int MODE = 1;

layout(binding = 0) readonly buffer Angles { float ang[]; };  // [H*W*3] degrees, 360 = invalid
layout(binding = 1) readonly buffer Range { uint range[]; };  // [6]
layout(binding = 2) buffer Scale { float scale[]; };          // [6]: MODE 0 writes, MODE 1 reads
layout(binding = 3) writeonly buffer Image { float img[]; };  // [H*W*3]

layout(push_constant) uniform Params {
  int n;  // H*W*3
} p;

void main() {
  const int i = flat_invocation_index();
  if (MODE == 0) {
    if (i >= 3) return;
    const float hi = uintBitsToFloat(range[i]), lo = uintBitsToFloat(0x7F800000u - range[3 + i]);
    precise float span = hi - lo;
    scale[i] = lo;
    scale[3 + i] = span > 0.0 ? div_rn(254.0, span) : 0.0;
    return;
  }
  if (i >= p.n) return;
  const int c = i % 3;
  float a = ang[i];
  a = a == 360.0 ? 255.0 : a;
  if (a < 255.0) {
    precise float v = (a - scale[c]) * scale[3 + c];
    a = v;
  }
  img[i] = float(uint(int(a)) & 255u);
}
