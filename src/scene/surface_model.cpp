#include "src/scene/surface_model.h"

#include <cmath>

#include "core/error.h"
#include "models/format/model_weights.h"

namespace vkpose {

SurfaceModel read_surface(const ModelWeights& weights, const ObjectInfo& object) {
  SurfaceModel s;
  if (!weights.has_surface(object.class_index)) return s;
  const std::vector<float> p = weights.f32(surface_points_tensor(object.class_index));
  const std::vector<float> n = weights.f32(surface_normals_tensor(object.class_index));
  for (size_t i = 0; i + 2 < p.size(); i += 3) {
    const Eigen::Vector3f normal(n[i], n[i + 1], n[i + 2]);
    if (std::abs(normal.norm() - 1.f) > 1e-3f)
      throw Error(weights.path() + ": " + surface_normals_tensor(object.class_index) + " row " + std::to_string(i / 3) +
                  " is not a unit vector (length " + std::to_string(normal.norm()) + ")");
    s.points.emplace_back(p[i], p[i + 1], p[i + 2]);
    s.normals.push_back(normal);
  }
  return s;
}

}  // namespace vkpose
