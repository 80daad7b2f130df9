// The implicit-GEMM kernel (shaders/gemm.comp) as ops record it: for b < batch,
//   C_b[M, N] = act(im2col(A_b)[M, K] * B_b[K, N] + bias) + R_b,
// where im2col reads a kh x kw, strided, padded window of the channels-last image A_b
// [h, w, cin] (a dense [M, K] matrix is the 1x1 case over an M x 1 image of K channels).
#pragma once
#include "engine/op.h"
#include "engine/ops/gemm.h"

namespace vkpose {

struct GemmKernel {
  int64_t M = 0, N = 0, K = 0;
  int64_t cin = 0, h = 0, w = 0, ow = 1, kh = 1, kw = 1, pad = 0;
  int64_t stride_y = 1, stride_x = 1;
  int64_t batch = 1, a_batch_stride = 0, b_batch_stride = 0, c_batch_stride = 0;  // in elements
  // A's pixels may be wider than cin: channel c of pixel p is element a_offset + p * a_row_stride + c
  // (0: a_row_stride = cin), so a GEMM can read a column window of a wider tensor.
  int64_t a_row_stride = 0, a_offset = 0;
  Epilogue epilogue;
  BufferRegion a, b, c;
  BufferRegion bias, residual;  // optional (buffer == VK_NULL_HANDLE when absent); bias is f32
  DType a_type = DType::F32, b_type = DType::F32, c_type = DType::F32, residual_type = DType::F32;  // F32 or F16
  double reported_flops = -1;   // what the profile counts; the GEMM's own FLOPs when negative

  static GemmKernel dense(int64_t M, int64_t N, int64_t K);
  double flops() const { return 2.0 * double(batch) * double(M) * double(N) * double(K); }
};

void record_gemm_kernel(RecordContext& ctx, const GemmKernel& k);

}  // namespace vkpose
