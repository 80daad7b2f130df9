// The point hierarchy RandLA-Net works on (official swin_de_pose/datasets/linemod/linemod_dataset.py Dataset.get_item, its DataProcessing.knn_search loop): level i has N_i points, the first N_i of
// level 0 (levels are nested prefixes of the shuffled cloud), with its neighbourhoods.
#pragma once
#include "engine/graph.h"

namespace vkpose {

struct PointLevel {
  Tensor xyz;     // f32 [N_i, 3], metres
  Tensor nei;     // i32 [N_i, K]: the K nearest level-i points of each level-i point, nearest first
  Tensor sub;     // i32 [N_{i+1}, K]: the first N_{i+1} rows of nei, max-pooled into level i+1
  Tensor interp;  // i32 [N_i, 1]: the nearest level-(i+1) point of each level-i point
};

}  // namespace vkpose
