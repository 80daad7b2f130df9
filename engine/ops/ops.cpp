#include "engine/ops/ops.h"

#include <memory>

namespace vkpose::ops {
namespace {
std::vector<Tensor> with_bias(Tensor a, Tensor b, Tensor bias) {
  std::vector<Tensor> in = {a, b};
  if (bias.valid()) in.push_back(bias);
  return in;
}
}  // namespace

Tensor matmul(Graph& g, Tensor a, Tensor b, Tensor bias, Epilogue e, const std::string& name) {
  return g.add1(std::make_unique<MatMul>(e), with_bias(a, b, bias), name);
}

Tensor conv2d(Graph& g, Tensor x, Tensor w, Tensor bias, ConvParams p, Epilogue e, const std::string& name) {
  return g.add1(std::make_unique<Conv2d>(p, e), with_bias(x, w, bias), name);
}

Tensor add(Graph& g, Tensor x, Tensor y, const std::string& name) { return g.add1(std::make_unique<Add>(), {x, y}, name); }

Tensor activate(Graph& g, Tensor x, Epilogue e, const std::string& name) {
  return g.add1(std::make_unique<Activate>(e), {x}, name);
}

Tensor layer_norm(Graph& g, Tensor x, Tensor gamma, Tensor beta, float eps, const std::string& name) {
  return g.add1(std::make_unique<LayerNorm>(eps), {x, gamma, beta}, name);
}

Tensor softmax(Graph& g, Tensor x, const std::string& name) { return g.add1(std::make_unique<Softmax>(), {x}, name); }

}  // namespace vkpose::ops
