// Matrix multiply and convolution, both lowered to the implicit-GEMM kernel shaders/gemm.comp.
#pragma once
#include <string>
#include <vector>

#include "engine/kernel_preferences.h"
#include "engine/op.h"

namespace vkpose {

// The tiles a tuner may choose for `shape` on this device (engine/tuning.h), the rule's tile
// first: one short list per tile rule, without tiles the device's workgroup limits refuse or
// whose workgroups would leave more than half their lanes idle on the shape. The GEMM parity
// tests run every one of them, so a tile added here is tested.
std::vector<GemmTiling> gemm_tile_candidates(const DeviceCaps& caps, const GemmShape& shape);

// The subgroup size S over which the kernel broadcasts rows with tile `t` (shaders/gemm.comp,
// BROADCAST_LANES), 0 for none: on devices whose tile rule is CpuFetchCalls (lavapipe from Mesa
// 25), with subgroup ballot in compute shaders, S of 4, 8 or 16, and XC, LOCAL and TM multiples
// of S.
int gemm_broadcast_lanes(const DeviceCaps& caps, const GemmTiling& t);

enum class Activation : int { None = 0, Relu = 1, LeakyRelu = 2, Gelu = 3 };
const char* activation_name(Activation a);

struct Epilogue {
  Activation act = Activation::None;
  float alpha = 0.2f;  // LeakyReLU slope
};

// out[M, N] = act(A[M, K] * B[K, N] + bias[N]) + residual[M, N]. A may have any rank >= 2
// (rows = all leading dimensions); inputs {A, B, [bias], [residual]}.
// A column window of A: out = act(A[..., offset : offset + count] * B + bias) + residual,
// read in place (count < 0: all columns).
struct ColumnWindow {
  int64_t offset = 0, count = -1;
};

class MatMul : public Op {
 public:
  MatMul(Epilogue epilogue, bool has_bias, bool has_residual, ColumnWindow columns = {})
      : epilogue_(epilogue), has_bias_(has_bias), has_residual_(has_residual), columns_(columns) {}
  std::string kind() const override { return "matmul"; }
  std::vector<TensorDesc> infer(const std::vector<TensorDesc>& in) const override;
  void record(RecordContext& ctx) const override;
  bool writes_f16() const override { return true; }

 private:
  Epilogue epilogue_;
  bool has_bias_, has_residual_;
  ColumnWindow columns_;
};

struct ConvParams {
  int stride = 1;
  int pad = 0;      // zero padding at the top and left
  int pad_end = 0;  // zero padding at the bottom and right
  static ConvParams same(int stride, int pad) { return {stride, pad, pad}; }
};

// Channels-last 2-D convolution: x [H, W, Cin], w [KH, KW, Cin, Cout], optional bias [Cout] and
// residual [OH, OW, Cout] -> [OH, OW, Cout], OH = (H + pad + pad_end - KH) / stride + 1.
class Conv2d : public Op {
 public:
  Conv2d(ConvParams params, Epilogue epilogue, bool has_bias, bool has_residual)
      : params_(params), epilogue_(epilogue), has_bias_(has_bias), has_residual_(has_residual) {}
  std::string kind() const override;
  std::vector<TensorDesc> infer(const std::vector<TensorDesc>& in) const override;
  void record(RecordContext& ctx) const override;
  bool writes_f16() const override { return true; }

 private:
  ConvParams params_;
  Epilogue epilogue_;
  bool has_bias_, has_residual_;
};

}  // namespace vkpose
