// The fusion of image and point features and the three SwinDePose heads (official swin_de_pose/models/SwinDePose.py: SwinDePose.__init__'s rgbd_seg_layer, ctr_ofst_layer, kp_ofst_layer and SwinDePose.forward) as engine
// graphs over channels-last point features [N, C].
#pragma once
#include "engine/graph.h"
#include "models/format/model_weights.h"

namespace vkpose {

// cat[image, point] along channels: image [N, uper_channels] (the UPerHead output sampled at the
// chosen pixels) first, then point [N, 2 d_0] (RandLA-Net) -> [N, fused_dim()].
Tensor add_fused_features(Graph& g, const ModelWeights& w, Tensor image, Tensor point);

struct HeadTensors {
  Tensor seg;  // [N, n_classes] logits
  Tensor ctr;  // [N, 3] point-to-centre offsets
  Tensor kp;   // [N, n_kps * 3] point-to-keypoint offsets, column k * 3 + xyz
};

// Each head: 3 x (1x1 conv + folded BatchNorm + ReLU), then the output conv (bias, no
// activation); the three first layers run as one GEMM, as they share their input.
// fused [N, fused_dim()].
HeadTensors add_heads(Graph& g, const ModelWeights& w, Tensor fused);

}  // namespace vkpose
