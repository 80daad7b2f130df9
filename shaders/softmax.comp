#version 450
// Softmax over the last dimension of a [rows, C] tensor, one row per invocation, max-subtracted.
layout(local_size_x_id = 0) in;

layout(binding = 0) readonly buffer X { float x[]; };
layout(binding = 1) writeonly buffer Y { float y[]; };

layout(push_constant) uniform Params {
  int rows, channels;
} p;

void main() {
  const int r = int(gl_GlobalInvocationID.x);
  if (r >= p.rows) return;
  const int base = r * p.channels;
  float mx = x[base];
  for (int c = 1; c < p.channels; ++c) mx = max(mx, x[base + c]);
  float sum = 0.0;
  for (int c = 0; c < p.channels; ++c) sum += exp(x[base + c] - mx);
  const float inv = 1.0 / sum;
  for (int c = 0; c < p.channels; ++c) y[base + c] = exp(x[base + c] - mx) * inv;
}
