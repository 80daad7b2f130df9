#version 450
// vkpose-variants: f16
// Adaptive average pooling of a channels-last image x [h, w, C] to [oh, ow, C] with PyTorch's
// bins: rows [floor(i h / oh), ceil((i + 1) h / oh)), likewise for columns; plain mean.
#extension GL_GOOGLE_include_directive : require
#include "grid.glsl"
#include "read_path.glsl"

layout(local_size_x_id = 0) in;

BUFFER_F32(0, x);
WRITE_F32(1, o);

layout(push_constant) uniform Params {
  int h, w, channels, oh, ow;
} p;

void main() {
  const int g = flat_invocation_index();
  if (g >= p.oh * p.ow * p.channels) return;
  const int c = g % p.channels, cell = g / p.channels;
  const int i = cell / p.ow, j = cell % p.ow;
  const int y0 = (i * p.h) / p.oh, y1 = ((i + 1) * p.h + p.oh - 1) / p.oh;
  const int x0 = (j * p.w) / p.ow, x1 = ((j + 1) * p.w + p.ow - 1) / p.ow;
  float sum = 0.0;
  for (int y = y0; y < y1; ++y)
    for (int xx = x0; xx < x1; ++xx) sum += bload1(x, (y * p.w + xx) * p.channels + c);
  store1(o, g, sum / float((y1 - y0) * (x1 - x0)));
}
