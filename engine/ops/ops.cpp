#include "engine/ops/ops.h"

#include <memory>

namespace vkpose::ops {
namespace {
std::vector<Tensor> operands(Tensor a, Tensor b, Tensor bias, Tensor residual) {
  std::vector<Tensor> in = {a, b};
  if (bias.valid()) in.push_back(bias);
  if (residual.valid()) in.push_back(residual);
  return in;
}
}  // namespace

Tensor matmul(Graph& g, Tensor a, Tensor b, Tensor bias, Epilogue e, const std::string& name, Tensor residual) {
  return g.add1(std::make_unique<MatMul>(e, bias.valid(), residual.valid()), operands(a, b, bias, residual), name);
}

Tensor matmul_columns(Graph& g, Tensor a, int64_t offset, Tensor b, Tensor bias, Epilogue e, const std::string& name) {
  return g.add1(std::make_unique<MatMul>(e, bias.valid(), false, ColumnWindow{offset, g.desc(b).dim(0)}),
                operands(a, b, bias, {}), name);
}

Tensor conv2d(Graph& g, Tensor x, Tensor w, Tensor bias, ConvParams p, Epilogue e, const std::string& name,
              Tensor residual) {
  return g.add1(std::make_unique<Conv2d>(p, e, bias.valid(), residual.valid()), operands(x, w, bias, residual), name);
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
