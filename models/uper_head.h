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

UperHeadOutputs add_uper_head(const WeightTensors& weights, const std::vector<Tensor>& stages);

}  // namespace vkpose
