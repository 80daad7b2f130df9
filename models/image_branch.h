// SwinDePose's image branch: Swin-T on the normal-angle image, UPerHead, and the final 4x
// bilinear upsampling evaluated only at the N sampled pixels.
#pragma once
#include <vector>

#include "models/swin_transformer.h"
#include "models/uper_head.h"
#include "models/weight_tensors.h"

namespace vkpose {

struct ImageBranch {
  SwinOutputs swin;
  UperHeadOutputs uper;
  Tensor point_features;     // [N, uper_channels]
};

// angle_image [H, W, 3] f32 (0..255), choose [N] i32 row-major pixel indices into H x W;
// winograd: UPerHead's 3x3 convolutions as Winograd (add_uper_head).
ImageBranch add_image_branch(const WeightTensors& weights, Tensor angle_image, Tensor choose, bool winograd = true);

}  // namespace vkpose
