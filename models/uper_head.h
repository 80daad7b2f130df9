// UPerHead as SwinDePose instantiates it (mmseg 0.29.1, no BatchNorm, ReLU): 1x1 laterals, the
// pyramid pooling module on the last stage, top-down additions, 3x3 FPN convolutions and the
// fused 3x3 bottleneck. Its classifier is never used.
#pragma once
#include <vector>

#include "models/weight_tensors.h"

namespace vkpose {

struct UperHeadOutputs {
  Tensor psp;  // PPM bottleneck on the last stage [h_3, w_3, channels]
  Tensor out;  // fused features at the first stage's resolution [h_0, w_0, channels]
};

// winograd: the 3x3 convolutions as Winograd F(4x4, 3x3) (4x fewer multiplies, 4x the weight
// memory: 36 instead of 9 values per kernel pair), else as direct convolutions.
UperHeadOutputs add_uper_head(const WeightTensors& weights, const std::vector<Tensor>& stages, bool winograd = true);

}  // namespace vkpose
