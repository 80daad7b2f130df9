#include "models/folded_conv.h"

#include "engine/ops/ops.h"
#include "models/weight_tensors.h"

namespace vkpose {

Tensor add_folded_conv(Graph& g, const ModelWeights& w, Tensor x, const std::string& prefix, Epilogue e) {
  const WeightTensors weight(g, w);
  return ops::matmul(g, x, weight(prefix + ".weight"), weight(prefix + ".bias"), e, prefix);
}

}  // namespace vkpose
