#include "tests/surface_sampling.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <random>
#include <vector>

namespace vkpose {
namespace {

Eigen::Vector3d area_vector(const Mesh& mesh, const std::array<int, 3>& tri) {  // |.| = 2 x area
  const Eigen::Vector3d& a = mesh.vertices[size_t(tri[0])];
  return (mesh.vertices[size_t(tri[1])] - a).cross(mesh.vertices[size_t(tri[2])] - a);
}

}  // namespace

Mesh scaled_mesh(const Mesh& mesh, double factor) {
  Mesh out = mesh;
  for (Eigen::Vector3d& v : out.vertices) v *= factor;
  return out;
}

double mesh_area(const Mesh& mesh) {
  double twice = 0;
  for (const auto& tri : mesh.triangles) twice += area_vector(mesh, tri).norm();
  return 0.5 * twice;
}

SurfaceModel sample_surface(const Mesh& mesh, int count, uint32_t seed) {
  std::vector<double> cumulative(mesh.triangles.size());
  double total = 0;
  for (size_t i = 0; i < mesh.triangles.size(); ++i) cumulative[i] = total += area_vector(mesh, mesh.triangles[i]).norm();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  SurfaceModel model;
  for (int k = 0; k < count; ++k) {
    const size_t i = size_t(std::upper_bound(cumulative.begin(), cumulative.end(), unit(rng) * total) - cumulative.begin());
    const auto& tri = mesh.triangles[std::min(i, mesh.triangles.size() - 1)];
    // Uniform in the triangle: sqrt of the first variate spreads the points evenly towards the base.
    const double s = std::sqrt(unit(rng)), r = unit(rng);
    const Eigen::Vector3d &a = mesh.vertices[size_t(tri[0])], &b = mesh.vertices[size_t(tri[1])], &c = mesh.vertices[size_t(tri[2])];
    model.points.push_back(((1 - s) * a + s * (1 - r) * b + s * r * c).cast<float>());
    model.normals.push_back(area_vector(mesh, tri).normalized().cast<float>());
  }
  return model;
}

}  // namespace vkpose
