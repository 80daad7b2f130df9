// An object's surface as the `.vkpw` carries it (convert.py --mesh): points sampled uniformly by
// area over the mesh with their outward unit normals, in the object frame, metres. Refinement
// aligns measured depth to it; verification renders it.
#pragma once
#include <vector>

#include <Eigen/Core>

namespace vkpose {

struct SurfaceModel {
  std::vector<Eigen::Vector3f> points;   // object frame, metres
  std::vector<Eigen::Vector3f> normals;  // unit, outward, one per point
  bool empty() const { return points.empty(); }
};

}  // namespace vkpose
