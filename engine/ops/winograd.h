// 3x3 convolution, stride 1, zero padding 1, by Winograd F(4x4, 3x3): 36 multiplies per 4x4
// output tile and channel pair instead of 144, i.e. 4x fewer than direct convolution. Input
// and output transforms are kernels of their own; the 36 products are one batched GEMM on the
// implicit-GEMM kernel. Processed in bands of tile rows so the workspace stays bounded.
#pragma once
#include <vector>

#include "engine/graph.h"
#include "engine/op.h"
#include "engine/ops/gemm.h"

namespace vkpose {

// G g G^T for every (ci, co): w [3, 3, Cin, Cout] -> u [36, Cin, Cout] (computed in double).
void winograd_f43_weights(const float* w, int64_t cin, int64_t cout, float* u);

// Inputs {x [H, W, Cin], transformed weights [36, Cin, Cout], [bias [Cout]], [residual [H, W, Cout]]}
// -> [H, W, Cout]; Cin and Cout multiples of 4.
class Conv3x3Winograd : public Op {
 public:
  Conv3x3Winograd(Epilogue e, bool has_bias, bool has_residual) : e_(e), has_bias_(has_bias), has_residual_(has_residual) {}
  std::string kind() const override { return "conv2d_3x3_winograd"; }
  std::vector<TensorDesc> infer(const std::vector<TensorDesc>& in) const override;
  std::vector<TensorDesc> scratch(const std::vector<TensorDesc>& in) const override;
  void record(RecordContext& ctx) const override;
  bool writes_f16() const override { return true; }

 private:
  Epilogue e_;
  bool has_bias_, has_residual_;
};

// A 3x3 convolution a build asked Winograd for, for the tuner (engine/tuning.h).
struct Conv3x3Problem {
  TensorDesc x;
  Epilogue epilogue;
};

// The choices a tuner may make for such a convolution (KernelPreferences::conv3x3_winograd):
// Winograd (true) and direct (false). The Winograd tests run each.
std::vector<bool> conv3x3_winograd_candidates();

namespace ops {
// `weights` are the plain [3, 3, Cin, Cout] values: transformed into the constant when the graph
// is compiled; a direct convolution (Conv2d) instead where the shape's tuned choice says so.
Tensor conv3x3_winograd(Graph& g, Tensor x, std::vector<float> weights, Tensor bias, Epilogue e = {},
                        const std::string& name = "", Tensor residual = {});
}  // namespace ops

}  // namespace vkpose
