#version 450
// vkpose-variants: f16
// mmseg's PatchMerging gather (nn.Unfold order): x [h, w, C] -> [ceil(h/2), ceil(w/2), 4C] with
// out[i, j, 4c + 2di + dj] = x[2i + di, 2j + dj, c], zero outside the grid (odd sizes are
// zero-padded at the bottom/right, on raw tokens). One vec4 (the 2x2 block of one channel) per
// invocation.
#extension GL_GOOGLE_include_directive : require
#include "grid.glsl"
#include "read_path.glsl"

layout(local_size_x_id = 0) in;

BUFFER_F32(0, x);
WRITE_F32(1, o);

layout(push_constant) uniform Params {
  int h, w, channels, oh, ow;
} p;

float at(int y, int xx, int c) { return (y < p.h && xx < p.w) ? bload1(x, (y * p.w + xx) * p.channels + c) : 0.0; }

void main() {
  const int g = flat_invocation_index();
  if (g >= p.oh * p.ow * p.channels) return;
  const int c = g % p.channels, cell = g / p.channels;
  const int y = 2 * (cell / p.ow), xx = 2 * (cell % p.ow);
  store4(o, g, vec4(at(y, xx, c), at(y, xx + 1, c), at(y + 1, xx, c), at(y + 1, xx + 1, c)));
}
