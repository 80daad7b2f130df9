// The point-wise convolution of RandLA-Net and the heads as the converter stores it: a 1x1
// conv with its BatchNorm folded in, i.e. y = act(x W + b) with W [in, out] and b [out]
// (weights_converter/README.md). Nothing about BatchNorm remains at run time.
#pragma once
#include <string>
#include <vector>

#include "engine/graph.h"
#include "engine/ops/gemm.h"
#include "models/format/model_weights.h"

namespace vkpose {

// act(x <prefix>.weight + <prefix>.bias) over the last dimension of x [..., in] -> [..., out].
Tensor add_folded_conv(Graph& g, const ModelWeights& w, Tensor x, const std::string& prefix, Epilogue e = {});

}  // namespace vkpose
