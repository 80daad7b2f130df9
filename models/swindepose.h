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
#include "models/format/model_weights.h"
#include "models/preprocess/preprocess_graph.h"

namespace vkpose {

struct SwinDePoseOptions {
  // RandLA-Net takes its neighbour, sub-sampling and interpolation indices from graph inputs
  // ("replay.nei<i>", "replay.sub<i>", "replay.interp<i>") instead of the KNN nodes, whose own
  // results stay readable in `pre.levels` (parity runs: verify.py).
  bool replay_indices = false;
  // UPerHead's 3x3 convolutions as Winograd F(4x4, 3x3): faster, 4x their weight memory (the
  // pose estimator drops it when the device's memory budget is too small, and in fp16: its
  // transformed weights stay f32, engine/ops/winograd.cpp).
  bool winograd = true;
  // The network's activations and conv/linear weights: F32, or F16 (fp16 storage, fp32
  // arithmetic). The preprocessing (depth, normals, the angle image, point coordinates and their
  // KNN levels) and the heads' outputs stay f32 either way.
  DType storage = DType::F32;
};

struct SwinDePoseGraph {
  PreprocessInputs in;  // the frame's graph inputs
  PreprocessOutputs pre;
  std::vector<PointLevel> levels;  // what RandLA-Net uses: pre.levels, or the replayed indices
  ImageBranch image;
  RandlaTensors points;
  Tensor fused;  // [N, uper_channels + 2 d_0], image features first
  HeadTensors heads;
};

// Adds the inputs and every stage, for the model's input size.
SwinDePoseGraph add_swindepose(Graph& g, const ModelWeights& weights, const SwinDePoseOptions& options = {});

}  // namespace vkpose
