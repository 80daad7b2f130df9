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

class ModelWeights;
struct ObjectInfo;
// The object's surface from the model file; empty when the file carries none. Throws naming the
// tensor when a normal is not of unit length.
SurfaceModel read_surface(const ModelWeights& weights, const ObjectInfo& object);

}  // namespace vkpose
