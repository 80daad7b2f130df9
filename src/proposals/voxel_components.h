// Points binned into cubic voxels, and the occupied voxels grouped into 26-connected components:
// the clusters of what is left of a depth frame once its support planes are removed.
#pragma once
#include <vector>

#include <Eigen/Core>

namespace vkpose {

struct Voxel {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();  // of its points
  int count = 0;                                   // points in it
};

struct VoxelComponents {
  double voxel_m = 0;                     // the edge length used (see voxel_components)
  std::vector<Voxel> voxels;
  std::vector<std::vector<int>> members;  // voxel indices of each component
  // The 26-neighbours of voxel i are neighbours[neighbour_start[i] .. neighbour_start[i + 1]).
  std::vector<int> neighbour_start, neighbours;
};

// Voxels of edge `voxel_m`, enlarged where needed so that every voxel coordinate fits the packed
// key (|coordinate| < 2^19 voxels).
VoxelComponents voxel_components(const std::vector<Eigen::Vector3f>& points, double voxel_m);

}  // namespace vkpose
