// The depth renderer against independent checks: a fronto-parallel quad at a known depth, a
// tilted quad against the analytic ray-plane depth, and the ape mesh against brute-force
// ray casting (Möller–Trumbore over every triangle) at sampled pixels; plus the PNG round trip.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <limits>

#include "core/error.h"
#include "src/io/depth_image.h"
#include "src/io/depth_render.h"
#include "src/io/ply_mesh.h"
#include "tests/test_data.h"

namespace vkpose {
namespace {

CameraIntrinsics camera() {
  CameraIntrinsics c;
  c.fx = 572.4114, c.fy = 573.57043, c.cx = 65.26, c.cy = 52.05, c.width = 131, c.height = 97;
  return c;
}

Mesh quad(double half) {  // in the model z = 0 plane
  Mesh m;
  m.vertices = {{-half, -half, 0}, {half, -half, 0}, {half, half, 0}, {-half, half, 0}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

Eigen::Vector3d ray(const CameraIntrinsics& c, int u, int v) { return {(u - c.cx) / c.fx, (v - c.cy) / c.fy, 1.0}; }

TEST(RenderScene, FlatQuadAtKnownDepth) {
  const Mesh m = quad(50);
  const CameraIntrinsics c = camera();
  const auto z = render_depth_float(c, {{&m, Eigen::Matrix3d::Identity(), {0, 0, 800}}});
  int covered = 0;
  for (int v = 0; v < c.height; ++v)
    for (int u = 0; u < c.width; ++u) {
      const Eigen::Vector3d p = ray(c, u, v) * 800.0;
      const bool inside = std::abs(p.x()) < 49.9 && std::abs(p.y()) < 49.9;
      const bool outside = std::abs(p.x()) > 50.1 || std::abs(p.y()) > 50.1;
      const float d = z[size_t(v) * c.width + u];
      if (inside) {
        EXPECT_NEAR(d, 800.f, 1e-3f) << u << "," << v;
      }
      if (outside) {
        EXPECT_EQ(d, 0.f) << u << "," << v;
      }
      covered += d > 0;
    }
  EXPECT_GT(covered, 3000);
}

TEST(RenderScene, TiltedQuadMatchesRayPlaneDepth) {
  const Mesh m = quad(60);
  const CameraIntrinsics c = camera();
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.6, Eigen::Vector3d(1, 0.4, 0).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(5, -3, 700);
  const auto z = render_depth_float(c, {{&m, R, t}});
  const Eigen::Vector3d n = R.col(2);
  int checked = 0;
  for (int v = 0; v < c.height; ++v)
    for (int u = 0; u < c.width; ++u) {
      const float d = z[size_t(v) * c.width + u];
      if (d == 0.f) continue;
      EXPECT_NEAR(d, n.dot(t) / n.dot(ray(c, u, v)), 1e-3) << u << "," << v;
      ++checked;
    }
  EXPECT_GT(checked, 1000);
}

double ray_cast(const Mesh& m, const Eigen::Matrix3d& R, const Eigen::Vector3d& t, const Eigen::Vector3d& dir) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& tri : m.triangles) {
    const Eigen::Vector3d a = R * m.vertices[tri[0]] + t, b = R * m.vertices[tri[1]] + t, c = R * m.vertices[tri[2]] + t;
    const Eigen::Vector3d e1 = b - a, e2 = c - a, p = dir.cross(e2);
    const double det = e1.dot(p);
    if (std::abs(det) < 1e-12) continue;
    const Eigen::Vector3d s = -a;
    const double bu = s.dot(p) / det;
    const Eigen::Vector3d q = s.cross(e1);
    const double bv = dir.dot(q) / det, s_ = e2.dot(q) / det;
    if (bu < 0 || bv < 0 || bu + bv > 1 || s_ <= 0) continue;
    best = std::min(best, s_ * dir.z());  // camera z of the hit
  }
  return best;
}

TEST(RenderScene, MeshDepthMatchesRayCasting) {
  const Mesh m = read_ply(test_data_dir() + "/lmo/models/obj_000001.ply");  // ape, mm
  const CameraIntrinsics c = camera();
  const Eigen::Matrix3d R = Eigen::AngleAxisd(2.0, Eigen::Vector3d(0.3, -1, 0.5).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(0, 0, 600);
  const DepthImage d = render_depth(c, {{&m, R, t}});
  int hits = 0;
  for (int v = 2; v < c.height; v += 7)
    for (int u = 3; u < c.width; u += 7) {
      const double want = ray_cast(m, R, t, ray(c, u, v));
      const uint16_t got = d.at(v, u);
      if (std::isinf(want)) {
        EXPECT_EQ(got, 0) << u << "," << v;
        continue;
      }
      EXPECT_NEAR(double(got), want, 0.5 + 1e-6) << u << "," << v;  // rounded to whole mm
      ++hits;
    }
  EXPECT_GT(hits, 20);
}

TEST(RenderScene, FloorNoiseAndHolesAndPngRoundTrip) {
  const CameraIntrinsics c = camera();
  const Plane floor{Eigen::Vector3d(0, -0.5, -1).normalized(), -900 / std::sqrt(1.25)};  // z = 900 at v = cy
  SensorNoise noise;
  noise.dropout = 0.1, noise.holes = 3, noise.seed = 4;
  const DepthImage clean = render_depth(c, {}, &floor);
  const DepthImage noisy = render_depth(c, {}, &floor, noise);
  EXPECT_EQ(clean.at(int(c.cy), 40), 900);
  size_t valid_clean = 0, valid_noisy = 0;
  for (size_t i = 0; i < clean.data.size(); ++i) {
    valid_clean += clean.data[i] > 0, valid_noisy += noisy.data[i] > 0;
    if (noisy.data[i]) {
      EXPECT_EQ(noisy.data[i], clean.data[i]);
    }
  }
  EXPECT_LT(valid_noisy, valid_clean * 0.95);
  EXPECT_GT(valid_noisy, valid_clean * 0.6);
  const std::string path = (std::filesystem::temp_directory_path() / "vkpose_render_test.png").string();
  write_depth_png(path, noisy);
  const DepthImage back = read_depth_png(path);
  EXPECT_EQ(back.width, noisy.width);
  EXPECT_EQ(back.data, noisy.data);
  std::filesystem::remove(path);
  EXPECT_THROW(read_depth_png(test_data_dir() + "/SOURCES.md"), Error);
}

}  // namespace
}  // namespace vkpose
