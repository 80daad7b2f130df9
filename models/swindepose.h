// The whole SwinDePose network as one engine graph (paper Fig. 2): depth preprocessing on the
// GPU, the image branch (Swin-T + UPerHead on the normal-angle image, sampled at the chosen
// pixels) beside the point branch (RandLA-Net on the 9-channel cloud), their fusion and the
// three heads. The builder returns the handles a frame writes and reads, and the scopes that
// time its stages; the inputs' and outputs' names are labels for diagnostics only.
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
  // RandLA-Net takes its neighbour, sub-sampling and interpolation indices from the graph inputs
  // SwinDePoseGraph::replay instead of the KNN nodes, whose own results stay readable in
  // `pre.levels` (parity runs: verify.py).
  bool replay_indices = false;
  // The image branch and the point cloud take the angle codes from the graph input
  // SwinDePoseGraph::replay.angle_image instead of the engine's angle image, which stays
  // readable in `pre` (parity runs; angle models only).
  bool replay_angles = false;
  // UPerHead's 3x3 convolutions as Winograd F(4x4, 3x3): faster, 4x their weight memory (the
  // pose estimator drops it when the device's memory budget is too small, and in fp16: its
  // transformed weights stay f32, engine/ops/winograd.cpp).
  bool winograd = true;
  // The network's activations and conv/linear weights: F32, or F16 (fp16 storage, fp32
  // arithmetic). The preprocessing (depth, normals, the angle image, point coordinates and their
  // KNN levels) and the heads' outputs stay f32 either way.
  DType storage = DType::F32;
};

// The graph inputs parity runs write instead of the engine's own results (invalid unless
// replayed).
struct ReplayInputs {
  // Per level: "replay.nei<i>", "replay.sub<i>", "replay.interp<i>", the shapes of PointLevel's.
  std::vector<Tensor> nei, sub, interp;
  Tensor angle_image;  // "replay.angles" f32 [H, W, 3]: angle codes 0..255, as PreprocessOutputs::angle_image
};

// The graph outputs a frame reads back.
struct SwinDePoseOutputs {
  Tensor xyz;  // "xyz0" f32 [N, 3]: the chosen points, metres
  Tensor seg;  // "seg" [N, n_classes] logits
  Tensor ctr;  // "ctr" [N, 3] point-to-centre offsets
  Tensor kp;   // "kp" [N, n_kps * 3] point-to-keypoint offsets
};

// The scopes of the stages a frame's GPU time is reported in (Program::scope_ms).
struct SwinDePoseStages {
  Scope preprocess, image_branch, point_branch, heads;  // heads: fusion and the three heads
};

struct SwinDePoseGraph {
  PreprocessInputs in;  // the frame's graph inputs
  ReplayInputs replay;
  SwinDePoseOutputs out;
  SwinDePoseStages stages;
  // Every stage's tensors (vkpose dump: models/swindepose_dump.h).
  PreprocessOutputs pre;
  std::vector<PointLevel> levels;  // what RandLA-Net uses: pre.levels, or the replayed indices
  Tensor cld;                      // what RandLA-Net uses: pre.cld, or the cloud of the replayed angles
  ImageBranch image;
  RandlaTensors points;
  Tensor fused;  // [N, uper_channels + 2 d_0], image features first
  HeadTensors heads;
};

// Adds the inputs, every stage and the outputs, for the model's input size. Throws an Error on
// replay_angles with a colour model.
SwinDePoseGraph add_swindepose(Graph& g, const ModelWeights& weights, const SwinDePoseOptions& options = {});

}  // namespace vkpose
