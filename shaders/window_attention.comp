#version 450
// vkpose-variants: ssbo f16
// Shifted-window multi-head self-attention (Swin W-MSA / SW-MSA), reading the QKV projection of
// the un-padded token grid in place: zero padding to whole windows, the cyclic shift and the
// window partition (and their reverses) are index arithmetic here, never copies.
//
// A padded token's input is zero (the padding comes after LayerNorm), so its q/k/v is the QKV
// bias; such tokens take part as keys and values, unmasked, exactly as in the reference.
// Each invocation computes TQ queries of one (window, head), with a streaming (online) softmax
// over the window's keys, so k and v are fetched once per TQ queries.
#extension GL_EXT_control_flow_attributes : require
#extension GL_GOOGLE_include_directive : require
#include "grid.glsl"
#include "read_path.glsl"

layout(local_size_x_id = 0) in;
layout(constant_id = 1) const int HD4 = 8;  // head dimension / 4
layout(constant_id = 2) const int TQ = 7;   // queries per invocation

READ_F32(0, qkv);       // [h*w, 3C] RGBA32F: q | k | v, heads contiguous
READ_F32(1, qkv_bias);  // [3C] RGBA32F: q/k/v of a padded token
READ_F32(2, rel_bias);  // [(2ws-1)^2, heads] R32F
WRITE_F32(3, out4);  // [h*w, C], heads contiguous

layout(push_constant) uniform Params {
  int h, w;        // token grid
  int hp, wp;      // padded to whole windows
  int ws, shift;   // window size; cyclic shift (0 for W-MSA)
  int windows_x;   // windows per row
  int heads, c4;   // heads; C / 4
  int groups;      // ceil(ws*ws / TQ)
  int total;       // windows * heads * groups
  float scale;     // head_dim^-0.5
  float mask_value;
} p;

// Original token index of window-local position `a` of window (wy, wx), or -1 for padding.
int token_of(int wy, int wx, int a) {
  int r = (wy * p.ws + a / p.ws + p.shift) % p.hp;
  int c = (wx * p.ws + a % p.ws + p.shift) % p.wp;
  return (r < p.h && c < p.w) ? r * p.w + c : -1;
}

// Shift-mask region of a position on the padded grid (shifted coordinates).
int region_of(int wy, int wx, int a) {
  if (p.shift == 0) return 0;
  int r = wy * p.ws + a / p.ws, c = wx * p.ws + a % p.ws;
  int lr = r < p.hp - p.ws ? 0 : (r < p.hp - p.shift ? 1 : 2);
  int lc = c < p.wp - p.ws ? 0 : (c < p.wp - p.shift ? 1 : 2);
  return 3 * lr + lc;
}

vec4 fetch(int token, int ch4) {
  return token < 0 ? load4(qkv_bias, ch4) : load4(qkv, token * 3 * p.c4 + ch4);
}

void main() {
  const int inv = flat_invocation_index();
  if (inv >= p.total) return;
  const int group = inv % p.groups;
  const int head = (inv / p.groups) % p.heads;
  const int window = inv / (p.groups * p.heads);
  const int wy = window / p.windows_x, wx = window % p.windows_x;
  const int n = p.ws * p.ws, span = 2 * p.ws - 1;
  const int q0 = group * TQ;

  vec4 q[TQ * HD4];
  vec4 acc[TQ * HD4];
  float m[TQ], l[TQ];
  int region_q[TQ];
  [[unroll]] for (int t = 0; t < TQ; ++t) {
    int a = min(q0 + t, n - 1);  // past the window's end: a duplicate, never stored
    int tok = token_of(wy, wx, a);
    [[unroll]] for (int d = 0; d < HD4; ++d) {
      q[t * HD4 + d] = fetch(tok, head * HD4 + d) * p.scale;
      acc[t * HD4 + d] = vec4(0.0);
    }
    m[t] = -1e30;
    l[t] = 0.0;
    region_q[t] = region_of(wy, wx, a);
  }

  for (int b = 0; b < n; ++b) {
    const int tok = token_of(wy, wx, b);
    const int region_k = region_of(wy, wx, b);
    vec4 k[HD4], v[HD4];
    [[unroll]] for (int d = 0; d < HD4; ++d) {
      k[d] = fetch(tok, p.c4 + head * HD4 + d);
      v[d] = fetch(tok, 2 * p.c4 + head * HD4 + d);
    }
    const int rb = b / p.ws, cb = b % p.ws;
    [[unroll]] for (int t = 0; t < TQ; ++t) {
      int a = min(q0 + t, n - 1);
      vec4 s4 = vec4(0.0);
      [[unroll]] for (int d = 0; d < HD4; ++d) s4 += q[t * HD4 + d] * k[d];
      int index = (a / p.ws - rb + p.ws - 1) * span + (a % p.ws - cb + p.ws - 1);
      float s = s4.x + s4.y + s4.z + s4.w + load1(rel_bias, index * p.heads + head) +
                (region_q[t] == region_k ? 0.0 : p.mask_value);
      float m_new = max(m[t], s);
      float correction = exp(m[t] - m_new), weight = exp(s - m_new);
      l[t] = l[t] * correction + weight;
      m[t] = m_new;
      [[unroll]] for (int d = 0; d < HD4; ++d) acc[t * HD4 + d] = acc[t * HD4 + d] * correction + weight * v[d];
    }
  }

  [[unroll]] for (int t = 0; t < TQ; ++t) {
    int a = q0 + t;
    if (a >= n) break;
    int tok = token_of(wy, wx, a);
    if (tok < 0) continue;  // padding: cropped away
    float inv_l = 1.0 / l[t];
    [[unroll]] for (int d = 0; d < HD4; ++d) store4(out4, tok * p.c4 + head * HD4 + d, acc[t * HD4 + d] * inv_l);
  }
}
