// RandLA-Net, the point branch of SwinDePose (official swin_de_pose/models/RandLA/RandLANet.py Network, as SwinDePose.forward uses it; weights_converter/reference/model.py),
// as an engine graph over channels-last point features [points, channels]:
//
//   fc0 -> 4 x { dilated residual block (local spatial encoding + 2 attentive poolings over the
//   K neighbours, shortcut, LeakyReLU) -> neighbour max-pool to the next level }
//   -> 4 decoders { nearest interpolation to the finer level, concat [skip, interpolated], conv }
//
// BatchNorm is folded into the convolutions by the converter. The neighbourhood indices come
// from outside (the KNN stage); levels are nested prefixes of the level-0 points.
#pragma once
#include <string>
#include <vector>

#include "engine/graph.h"
#include "models/point_levels.h"
#include "models/format/model_weights.h"

namespace vkpose {

// The named stages (for parity tests and profiling); only what a graph output uses is computed.
struct RandlaTensors {
  Tensor fc0;                      // [N, fc0_out]
  std::vector<Tensor> enc;         // enc[i] [N_i, 2 d_i]: dilated residual block i
  std::vector<Tensor> pool;        // pool[i] [N_{i+1}, 2 d_i]: its neighbour max-pool
  std::vector<Tensor> dec;         // dec[j] [N_{L-1-j}, c_j]: decoder j (finest last)
  Tensor features() const { return dec.back(); }  // [N, 2 d_0]: the point features
};

// cld [N, randla_in_c] f32: the 9 point channels (xyz, angle codes, normal) in the official
// order; `levels` one entry per RandLA level (randla_d_out.size()). Throws an Error naming the
// level and tensor when a shape does not fit the configuration or the other levels.
RandlaTensors add_randla_net(Graph& g, const ModelWeights& w, Tensor cld, const std::vector<PointLevel>& levels);

}  // namespace vkpose
