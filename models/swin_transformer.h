// Swin-T backbone exactly as mmseg 0.29.1 builds it for SwinDePose: 4x4 patch embedding, four
// stages of (shifted-)window transformer blocks with PatchMerging in between, and a LayerNorm
// on each stage's output.
#pragma once
#include <vector>

#include "models/weight_tensors.h"

namespace vkpose {

// image [H, W, in_chans] f32 -> one feature map per stage, [h_i, w_i, embed_dim * 2^i]
// (h_0 = ceil(H / patch), halving, rounding up, per stage).
std::vector<Tensor> add_swin_transformer(const WeightTensors& weights, Tensor image);

}  // namespace vkpose
