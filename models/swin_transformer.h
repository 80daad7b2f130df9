// Swin-T backbone exactly as mmseg 0.29.1 builds it for SwinDePose: 4x4 patch embedding, four
// stages of (shifted-)window transformer blocks with PatchMerging in between, and a LayerNorm
// on each stage's output.
#pragma once
#include <vector>

#include "models/weight_tensors.h"

namespace vkpose {

struct SwinOutputs {
  Tensor patch_embed;          // [h_0, w_0, embed_dim] after the embedding LayerNorm
  std::vector<Tensor> stages;  // per stage [h_i, w_i, embed_dim * 2^i] after norm_i
};

// image [H, W, in_chans] f32; h_0 = ceil(H / patch), then halving (rounding up) per stage.
SwinOutputs add_swin_transformer(const WeightTensors& weights, Tensor image);

}  // namespace vkpose
