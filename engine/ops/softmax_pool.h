// Softmax-weighted pooling over the neighbour axis (shaders/softmax_pool.comp).
#pragma once
#include <string>

#include "engine/graph.h"
#include "engine/op.h"

namespace vkpose {

// inputs {x [R, K, C], scores [R, K, C]} f32 -> [R, C]:
//   y[r, c] = sum_k x[r, k, c] * softmax over k of scores[r, k, c]
// (attentive pooling: the softmax runs over the K neighbours, per row and channel).
class SoftmaxPool : public Op {
 public:
  std::string kind() const override { return "softmax_pool"; }
  std::vector<TensorDesc> infer(const std::vector<TensorDesc>& in) const override;
  void record(RecordContext& ctx) const override;
  bool writes_f16() const override { return true; }
};

namespace ops {
Tensor softmax_pool(Graph& g, Tensor x, Tensor scores, const std::string& name = "");
}

}  // namespace vkpose
