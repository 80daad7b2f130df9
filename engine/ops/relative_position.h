// Relative position encoding of point neighbourhoods (shaders/relative_position.comp).
#pragma once
#include <string>

#include "engine/graph.h"
#include "engine/op.h"

namespace vkpose {

// inputs {xyz [M, 3] f32, index [R, K] i32} with R <= M: query point r is xyz[r] (queries are a
// prefix of the points), its neighbours xyz[index[r, k]] (clamped into [0, M)).
// Output [R, K, 10]: [ |p - q|, p - q (3), p (3), q (3) ] per (query p, neighbour q).
class RelativePosition : public Op {
 public:
  static constexpr int kChannels = 10;
  std::string kind() const override { return "relative_position"; }
  std::vector<TensorDesc> infer(const std::vector<TensorDesc>& in) const override;
  void record(RecordContext& ctx) const override;
  bool writes_f16() const override { return true; }
};

namespace ops {
Tensor relative_position(Graph& g, Tensor xyz, Tensor index, const std::string& name = "");
}

}  // namespace vkpose
