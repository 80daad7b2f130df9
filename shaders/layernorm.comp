#version 450
// LayerNorm over the last (channel) dimension of a [rows, C] tensor, one row per invocation:
// two passes (mean, then centred variance) as PyTorch does, biased variance, then affine.
layout(local_size_x_id = 0) in;

layout(binding = 0) readonly buffer X { float x[]; };
layout(binding = 1) readonly buffer Gamma { float gamma[]; };
layout(binding = 2) readonly buffer Beta { float beta[]; };
layout(binding = 3) writeonly buffer Y { float y[]; };

layout(push_constant) uniform Params {
  int rows, channels;
  int in_stride, out_stride;  // elements between rows
  float eps;
} p;

void main() {
  const int r = int(gl_GlobalInvocationID.x);
  if (r >= p.rows) return;
  const int xi = r * p.in_stride, yi = r * p.out_stride;
  float sum = 0.0;
  for (int c = 0; c < p.channels; ++c) sum += x[xi + c];
  const float mean = sum / float(p.channels);
  float sq = 0.0;
  for (int c = 0; c < p.channels; ++c) {
    float d = x[xi + c] - mean;
    sq += d * d;
  }
  const float inv = inversesqrt(sq / float(p.channels) + p.eps);
  for (int c = 0; c < p.channels; ++c) y[yi + c] = (x[xi + c] - mean) * inv * gamma[c] + beta[c];
}
