#include "models/folded_conv.h"

#include "engine/ops/ops.h"

namespace vkpose {

Tensor weight_constant(Graph& g, const ModelWeights& w, const std::string& name) {
  return g.constant(name, w.tensor(name).shape, w.f32(name));
}

Tensor add_folded_conv(Graph& g, const ModelWeights& w, Tensor x, const std::string& prefix, Epilogue e) {
  return ops::matmul(g, x, weight_constant(g, w, prefix + ".weight"), weight_constant(g, w, prefix + ".bias"), e, prefix);
}

}  // namespace vkpose
