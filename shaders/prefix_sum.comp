#version 450
// Exclusive prefix sum of n int32 in one workgroup: invocation t owns a contiguous run of ivec4
// chunks, sums it, the workgroup scans the run totals in shared memory (log2(L) steps), and each
// invocation rewrites its run with its offset. One pass over the data per phase and only
// 2·log2(L) barriers, which suits lavapipe (one core runs the workgroup; barriers are coroutine
// switches); for the sizes used here (≤ a few 100k) it is also cheap on GPUs.
// Both buffers are bound padded to 16 bytes; elements at or beyond n read as 0.
layout(local_size_x_id = 0) in;

layout(binding = 0) readonly buffer In { ivec4 x[]; };
layout(binding = 1) writeonly buffer Out { ivec4 y[]; };
layout(push_constant) uniform Params { int n; } p;

shared int run_total[gl_WorkGroupSize.x];

ivec4 load(int c) {
  const ivec4 v = x[c];
  const ivec4 i = 4 * c + ivec4(0, 1, 2, 3);
  return ivec4(i.x < p.n ? v.x : 0, i.y < p.n ? v.y : 0, i.z < p.n ? v.z : 0, i.w < p.n ? v.w : 0);
}

void main() {
  const int L = int(gl_WorkGroupSize.x), t = int(gl_LocalInvocationID.x);
  const int chunks = (p.n + 3) / 4, per = (chunks + L - 1) / L;
  const int c0 = min(t * per, chunks), c1 = min(c0 + per, chunks);
  int sum = 0;
  for (int c = c0; c < c1; ++c) {
    const ivec4 v = load(c);
    sum += v.x + v.y + v.z + v.w;
  }
  run_total[t] = sum;
  barrier();
  // Inclusive Hillis-Steele scan of the run totals.
  for (int d = 1; d < L; d *= 2) {
    const int add = t >= d ? run_total[t - d] : 0;
    barrier();
    run_total[t] += add;
    barrier();
  }
  int acc = run_total[t] - sum;
  for (int c = c0; c < c1; ++c) {
    const ivec4 v = load(c);
    y[c] = acc + ivec4(0, v.x, v.x + v.y, v.x + v.y + v.z);
    acc += v.x + v.y + v.z + v.w;
  }
}
