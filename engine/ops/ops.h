// Graph builders: what model code calls. Each adds one node and returns its output.
#pragma once
#include "engine/graph.h"
#include "engine/ops/elementwise.h"
#include "engine/ops/gemm.h"
#include "engine/ops/norm.h"

namespace vkpose::ops {

// Optional operands are left invalid (`Tensor{}`) when absent; `residual` is added last.
Tensor matmul(Graph& g, Tensor a, Tensor b, Tensor bias = {}, Epilogue e = {}, const std::string& name = "",
              Tensor residual = {});
// The same on the columns [offset, offset + B's rows) of a, read in place.
Tensor matmul_columns(Graph& g, Tensor a, int64_t offset, Tensor b, Tensor bias = {}, Epilogue e = {},
                      const std::string& name = "");
Tensor conv2d(Graph& g, Tensor x, Tensor w, Tensor bias = {}, ConvParams p = {}, Epilogue e = {},
              const std::string& name = "", Tensor residual = {});
Tensor add(Graph& g, Tensor x, Tensor y, const std::string& name = "");
Tensor activate(Graph& g, Tensor x, Epilogue e, const std::string& name = "");
Tensor layer_norm(Graph& g, Tensor x, Tensor gamma, Tensor beta, float eps = 1e-5f, const std::string& name = "");
Tensor softmax(Graph& g, Tensor x, const std::string& name = "");

}  // namespace vkpose::ops
