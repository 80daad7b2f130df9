#include "src/io/depth_render.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "core/error.h"

namespace vkpose {

std::vector<float> render_depth_float(const CameraIntrinsics& cam, const std::vector<PosedMesh>& meshes,
                                      const Plane* floor) {
  if (cam.width <= 0 || cam.height <= 0) throw Error("render: camera width and height must be set");
  const int W = cam.width, H = cam.height;
  std::vector<float> z(size_t(W) * H, 0.f);
  constexpr double kNear = 1e-6;
  if (floor)
    for (int v = 0; v < H; ++v)
      for (int u = 0; u < W; ++u) {
        const Eigen::Vector3d ray((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0);
        const double den = floor->normal.dot(ray);
        if (std::abs(den) < 1e-12) continue;
        const double d = floor->offset / den;  // ray z = 1, so this is the depth
        if (d > kNear) z[size_t(v) * W + u] = float(d);
      }
  for (const PosedMesh& pm : meshes) {
    std::vector<Eigen::Vector3d> p(pm.mesh->vertices.size());  // (u, v, 1/z)
    std::vector<bool> front(p.size());
    for (size_t i = 0; i < p.size(); ++i) {
      const Eigen::Vector3d c = pm.R * pm.mesh->vertices[i] + pm.t;
      front[i] = c.z() > kNear;
      p[i] = {cam.fx * c.x() / c.z() + cam.cx, cam.fy * c.y() / c.z() + cam.cy, 1.0 / c.z()};
    }
    for (const auto& tri : pm.mesh->triangles) {
      if (!front[tri[0]] || !front[tri[1]] || !front[tri[2]]) continue;  // no near-plane clipping
      const Eigen::Vector3d &a = p[tri[0]], &b = p[tri[1]], &c = p[tri[2]];
      const double area = (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
      if (std::abs(area) < 1e-12) continue;
      const int u0 = std::max(0, int(std::ceil(std::min({a.x(), b.x(), c.x()}))));
      const int u1 = std::min(W - 1, int(std::floor(std::max({a.x(), b.x(), c.x()}))));
      const int v0 = std::max(0, int(std::ceil(std::min({a.y(), b.y(), c.y()}))));
      const int v1 = std::min(H - 1, int(std::floor(std::max({a.y(), b.y(), c.y()}))));
      for (int v = v0; v <= v1; ++v)
        for (int u = u0; u <= u1; ++u) {
          // Barycentric weights of the pixel centre; inside when all share the sign of the area.
          const double w0 = ((b.x() - u) * (c.y() - v) - (b.y() - v) * (c.x() - u)) / area;
          const double w1 = ((c.x() - u) * (a.y() - v) - (c.y() - v) * (a.x() - u)) / area;
          const double w2 = 1.0 - w0 - w1;
          if (w0 < 0 || w1 < 0 || w2 < 0) continue;
          const double depth = 1.0 / (w0 * a.z() + w1 * b.z() + w2 * c.z());  // 1/z is affine on screen
          float& dst = z[size_t(v) * W + u];
          if (dst == 0.f || depth < dst) dst = float(depth);
        }
    }
  }
  return z;
}

DepthImage render_depth(const CameraIntrinsics& cam, const std::vector<PosedMesh>& meshes, const Plane* floor,
                        const SensorNoise& noise) {
  const std::vector<float> z = render_depth_float(cam, meshes, floor);
  DepthImage d;
  d.width = cam.width, d.height = cam.height;
  d.data.assign(z.size(), 0);
  std::mt19937 rng(noise.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (size_t i = 0; i < z.size(); ++i) {
    if (z[i] <= 0) continue;
    double v = z[i] + (noise.sigma > 0 ? noise.sigma * gauss(rng) : 0.0);
    if (noise.max_depth > 0 && v > noise.max_depth) continue;
    if (noise.dropout > 0 && unit(rng) < noise.dropout) continue;
    d.data[i] = uint16_t(std::clamp(std::lround(v), 0L, 65535L));
  }
  for (int h = 0; h < noise.holes; ++h) {
    const int w = 1 + int(unit(rng) * noise.max_hole_size), hh = 1 + int(unit(rng) * noise.max_hole_size);
    const int u0 = int(unit(rng) * d.width), v0 = int(unit(rng) * d.height);
    for (int v = v0; v < std::min(d.height, v0 + hh); ++v)
      for (int u = u0; u < std::min(d.width, u0 + w); ++u) d.data[size_t(v) * d.width + u] = 0;
  }
  return d;
}

}  // namespace vkpose
