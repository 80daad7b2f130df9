#include "src/pipeline/object_points.h"

#include <algorithm>
#include <cmath>

namespace vkpose {

std::vector<Eigen::Vector3f> object_points(const MetricDepth& scene, const std::vector<SupportPlane>& planes,
                                           const Eigen::Vector3d& centre, const ObjectPointsOptions& o) {
  std::vector<Eigen::Vector3f> out;
  if (!(centre.z() > 1e-3) || !(o.radius_m > 0) || scene.width <= 0 || scene.height <= 0) return out;
  // The pixels of the sphere's bounding box (its projection is within this box for z > radius).
  const double z_near = std::max(centre.z() - o.radius_m, 1e-3);
  const Eigen::Vector2d c = scene.project(centre);
  const double rx = scene.camera.fx * o.radius_m / z_near, ry = scene.camera.fy * o.radius_m / z_near;
  const int u0 = std::max(0, int(std::floor(c.x() - rx))), u1 = std::min(scene.width - 1, int(std::ceil(c.x() + rx)));
  const int v0 = std::max(0, int(std::floor(c.y() - ry))), v1 = std::min(scene.height - 1, int(std::ceil(c.y() + ry)));
  if (u0 > u1 || v0 > v1) return out;
  const Eigen::Vector3f cf = centre.cast<float>();
  const float r2 = float(o.radius_m * o.radius_m);
  auto collect = [&](int stride) {
    out.clear();
    for (int v = v0; v <= v1; v += stride)
      for (int u = u0; u <= u1; u += stride) {
        const float z = scene.at(u, v);
        if (!(z > 0)) continue;
        const Eigen::Vector3f p = scene.point(u, v, z);
        if ((p - cf).squaredNorm() > r2) continue;
        const bool on_plane = std::any_of(planes.begin(), planes.end(), [&](const SupportPlane& pl) {
          return std::abs(pl.distance(p.cast<double>())) < o.plane_margin_m;
        });
        if (!on_plane) out.push_back(p);
      }
  };
  // The stride that keeps the box's pixels near max_points, then coarser until they fit.
  const double box = double(u1 - u0 + 1) * (v1 - v0 + 1);
  int stride = std::max(1, int(std::floor(std::sqrt(box / std::max(1, o.max_points) * 0.5))));
  for (collect(stride); int(out.size()) > o.max_points; collect(++stride)) {
  }
  return out;
}

}  // namespace vkpose
