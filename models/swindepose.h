// The whole SwinDePose network as one engine graph (paper Fig. 2): depth preprocessing on the
// GPU, the image branch (Swin-T + UPerHead on the normal-angle image, sampled at the chosen
// pixels) beside the point branch (RandLA-Net on the 9-channel cloud), their fusion and the
// three heads.
#pragma once
#include <vector>

#include "engine/graph.h"
#include "models/heads.h"
#include "models/image_branch.h"
#include "models/randla_net.h"
#include "src/model_weights.h"
#include "src/preprocess/preprocess_graph.h"

namespace vkpose {

struct SwinDePoseGraph {
  // Graph inputs: "depth" f32 [H, W] (hole-filled, raw units), "camera" f32 [4] (fx, fy, cx, cy),
  // "choose" i32 [N] (sampled pixel indices).
  Tensor depth, camera, choose;
  PreprocessOutputs pre;
  ImageBranch image;
  RandlaTensors points;
  Tensor fused;  // [N, uper_channels + 2 d_0], image features first
  HeadTensors heads;
};

// Adds the inputs and every stage for an H x W depth image.
SwinDePoseGraph add_swindepose(Graph& g, const ModelWeights& weights, int64_t height, int64_t width);

}  // namespace vkpose
