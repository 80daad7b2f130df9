// Neighbour, sub-sampling and interpolation indices of the point levels, read from a file to be
// used instead of the engine's own KNN (vkpose dump --indices: parity runs replay the reference's
// indices, so that a near-tie decided differently cannot hide or fake a network error).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "core/model_config.h"

namespace vkpose {

struct PointIndices {
  // Per level i: nei [N_i * K], sub [N_{i+1} * K], interp [N_i] (row-major).
  std::vector<std::vector<int32_t>> nei, sub, interp;
};

// A safetensors file with I32 tensors in the golden layout: pre.cld_nei_idx<i> [1, N_i, K],
// pre.cld_sub_idx<i> [1, N_{i+1}, K] and pre.cld_interp_idx<i> [1, N_i, 1] for every level, other
// tensors ignored. Throws naming the file and the tensor on a missing tensor, another dtype or
// shape, or an index outside its level.
PointIndices read_point_indices(const std::string& path, const ModelConfig& config);

}  // namespace vkpose
