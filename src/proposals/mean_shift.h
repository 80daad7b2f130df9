// Modes of a cluster of voxels under a flat (uniform ball) kernel: where objects that touch each
// other get their own centres.
#pragma once
#include <vector>

#include <Eigen/Core>

#include "src/proposals/voxel_components.h"

namespace vkpose {

// Mean shift over the voxels `members` of `voxels`, each weighted by its point count, with a
// kernel of `radius`. It starts from one seed per occupied cell of a grid of edge `radius` (the
// cell's mean), runs each to convergence and merges modes closer than radius / 2; the first of
// a merged group (seeds in order of falling cell weight) is kept. Deterministic.
std::vector<Eigen::Vector3d> mean_shift_modes(const std::vector<Voxel>& voxels, const std::vector<int>& members,
                                              double radius);

}  // namespace vkpose
