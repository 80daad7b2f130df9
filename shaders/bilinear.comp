#version 450
// vkpose-variants: ssbo f16
// Bilinear resampling of a channels-last image x [h, w, C] (PyTorch F.interpolate, bilinear,
// align_corners=False, same float arithmetic), either onto a whole output grid [oh, ow, C]
// (+ an optional addend of that shape), or (AT_PIXELS) only at listed pixels of a virtual
// oh x ow output: out[n, C] = resize(x)[pixel[n]], without ever building the full output.
#extension GL_EXT_control_flow_attributes : require
#extension GL_GOOGLE_include_directive : require
#include "grid.glsl"
#include "read_path.glsl"

layout(local_size_x_id = 0) in;
layout(constant_id = 1) const bool AT_PIXELS = false;
layout(constant_id = 2) const bool HAS_ADDEND = false;
layout(constant_id = 3) const bool VEC4 = true;  // C % 4 == 0

READ_F32(0, x4);      // RGBA32F view
READ_F32(1, x1);      // R32F view
READ_I32(2, pixels);  // [n] R32I, row-major pixel index (AT_PIXELS)
BUFFER_F32(3, addend);
WRITE_F32(4, o4);
WRITE_F32(5, o1);  // the same buffer as o4

layout(push_constant) uniform Params {
  int h, w, channels;
  int oh, ow;
  int outputs;  // oh * ow, or the number of listed pixels
  float scale_y, scale_x;  // h / oh, w / ow
} p;

vec4 load(int pixel, int c) {
  if (VEC4) return load4(x4, (pixel * p.channels + c) >> 2);
  vec4 v;
  [[unroll]] for (int j = 0; j < 4; ++j) v[j] = load1(x1, pixel * p.channels + min(c + j, p.channels - 1));
  return v;
}

// PyTorch's area_pixel_compute_source_index (non-cubic): clamp negative sources to 0.
float source(float scale, int dst) { return max(scale * (float(dst) + 0.5) - 0.5, 0.0); }

void main() {
  const int c4s = (p.channels + 3) / 4;
  const int g = flat_invocation_index();
  const int o = g / c4s, c = (g % c4s) * 4;
  if (o >= p.outputs) return;
  const int pix = AT_PIXELS ? clamp(iload1(pixels, o), 0, p.oh * p.ow - 1) : o;
  const int oy = pix / p.ow, ox = pix % p.ow;

  const float sy = source(p.scale_y, oy), sx = source(p.scale_x, ox);
  const int y0 = int(sy), x0 = int(sx);
  const int y1 = y0 < p.h - 1 ? y0 + 1 : y0, x1 = x0 < p.w - 1 ? x0 + 1 : x0;
  const float ly1 = sy - float(y0), lx1 = sx - float(x0);
  const float ly0 = 1.0 - ly1, lx0 = 1.0 - lx1;
  vec4 v = ly0 * (lx0 * load(y0 * p.w + x0, c) + lx1 * load(y0 * p.w + x1, c)) +
           ly1 * (lx0 * load(y1 * p.w + x0, c) + lx1 * load(y1 * p.w + x1, c));
  if (HAS_ADDEND) v += bload4(addend, (o * p.channels + c) >> 2);  // VEC4 only (checked by the op)

  const int e = o * p.channels + c;
  if (VEC4) {
    store4(o4, e >> 2, v);
  } else {
    [[unroll]] for (int j = 0; j < 4; ++j)
      if (c + j < p.channels) store1(o1, e + j, v[j]);
  }
}
