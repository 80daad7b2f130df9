#version 450
// vkpose-variants: f16
// z = op(x, y) over contiguous tensors, VEC4S vec4 per invocation (unrolled, no loop: the fast
// shape for memory-bound kernels on lavapipe). Buffers are bound rounded up to 16 bytes.
#extension GL_EXT_control_flow_attributes : require
#extension GL_GOOGLE_include_directive : require
#include "grid.glsl"
#include "activation.glsl"
#include "read_path.glsl"

layout(local_size_x_id = 0) in;
layout(constant_id = 1) const int OP = 0;     // 0: x + y, 1: act(x)
layout(constant_id = 2) const int ACT = ACT_NONE;
layout(constant_id = 3) const int VEC4S = 4;

BUFFER_F32(0, x);
BUFFER_F32(1, y);  // unused (bound to x) for OP 1
WRITE_F32(2, z);

layout(push_constant) uniform Params {
  int n4;  // vec4 count
  float alpha;
} p;

void main() {
  const int base = flat_invocation_index() * VEC4S;
  [[unroll]] for (int i = 0; i < VEC4S; ++i) {
    int idx = base + i;
    if (idx < p.n4) store4(z, idx, OP == 0 ? bload4(x, idx) + bload4(y, idx) : activate(bload4(x, idx), ACT, p.alpha));
  }
}
