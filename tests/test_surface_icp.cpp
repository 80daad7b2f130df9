// SurfaceIndex against brute force; refine_pose on depth points of the LM-O ape made by the triangle
// z-buffer (src/io/depth_render.h) at a known pose, with sensor noise and 30 % outliers from the
// floor it stands on and a box beside it, so the truth comes from the renderer, not from the model
// the refinement aligns to.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <random>

#include "core/error.h"
#include "src/io/depth_render.h"
#include "src/io/ply_mesh.h"
#include "src/refine/surface_icp.h"
#include "src/refine/surface_index.h"
#include "tests/surface_sampling.h"
#include "tests/linemod_camera.h"
#include "tests/test_data.h"

namespace vkpose {
namespace {

SurfaceNearest brute_force_nearest(const std::vector<Eigen::Vector3f>& points, const Eigen::Vector3f& q, int excluded = -1) {
  SurfaceNearest best;
  for (size_t i = 0; i < points.size(); ++i) {
    const double d2 = (points[i].cast<double>() - q.cast<double>()).squaredNorm();
    if (int(i) != excluded && d2 < best.squared_distance) best = {int(i), d2};  // strict: ties keep the lower index
  }
  return best;
}

std::vector<Eigen::Vector3f> random_points(size_t count, std::mt19937& rng) {
  std::uniform_real_distribution<float> coord(-0.05f, 0.05f);
  std::vector<Eigen::Vector3f> p(count);
  for (auto& x : p) x = {coord(rng), coord(rng), coord(rng)};
  return p;
}

// Coordinates on a 1/128 grid: squared distances are exact in double, so many queries have
// several equally near points and the lower-index rule decides.
std::vector<Eigen::Vector3f> grid_points(size_t count, std::mt19937& rng) {
  std::uniform_int_distribution<int> cell(-4, 4);
  std::vector<Eigen::Vector3f> p(count);
  for (auto& x : p) x = Eigen::Vector3f(float(cell(rng)), float(cell(rng)), float(cell(rng))) / 128.f;
  return p;
}

TEST(SurfaceIndex, MatchesBruteForceOnAwkwardSizes) {
  std::mt19937 rng(11);
  for (const size_t size : {1u, 2u, 7u, 1000u, 3001u})
    for (const bool on_grid : {false, true}) {
      const auto points = on_grid ? grid_points(size, rng) : random_points(size, rng);
      const SurfaceIndex index(points);
      ASSERT_EQ(index.size(), size);
      std::vector<Eigen::Vector3f> queries = on_grid ? grid_points(300, rng) : random_points(300, rng);
      for (int i = 0; i < 100; ++i) queries.push_back(1.5f * queries[size_t(i)]);  // some outside the points' box
      for (int i = 0; i < 50; ++i) queries.push_back(points[size_t(i) % size]);       // exactly on a point
      for (const Eigen::Vector3f& q : queries) {
        const SurfaceNearest expected = brute_force_nearest(points, q);
        const SurfaceNearest got = index.nearest(q);
        ASSERT_EQ(got.index, expected.index) << "size " << size << " grid " << on_grid << " q " << q.transpose();
        if (on_grid) {
          ASSERT_EQ(got.squared_distance, expected.squared_distance);
        } else {
          ASSERT_DOUBLE_EQ(got.squared_distance, expected.squared_distance);  // the sums' order may differ
        }
      }
    }
}

TEST(SurfaceIndex, BoundAndHintKeepTheExactAnswer) {
  std::mt19937 rng(12);
  const auto points = grid_points(1000, rng);
  const SurfaceIndex index(points);
  std::uniform_int_distribution<int> any(0, 999);
  const double bound = std::pow(1.5 / 128, 2);
  for (const Eigen::Vector3f& q : random_points(500, rng)) {
    const SurfaceNearest expected = brute_force_nearest(points, 1.2f * q);
    EXPECT_EQ(index.nearest(1.2f * q, std::numeric_limits<double>::infinity(), any(rng)).index, expected.index);
    EXPECT_EQ(index.nearest(1.2f * q, bound, any(rng)).index, expected.squared_distance <= bound ? expected.index : -1);
    const SurfaceNearest unbounded = index.nearest(1.2f * q);
    EXPECT_EQ(index.nearest(1.2f * q, unbounded.squared_distance).index, expected.index);  // the bound is inclusive
  }
}

TEST(SurfaceIndex, NearestOtherSkipsTheQueryPoint) {
  std::mt19937 rng(13);
  for (const size_t size : {2u, 7u, 1000u}) {
    const auto points = grid_points(size, rng);  // with duplicates: the nearest other is then at 0
    const SurfaceIndex index(points);
    for (size_t i = 0; i < size; ++i) {
      const SurfaceNearest expected = brute_force_nearest(points, points[i], int(i));
      const SurfaceNearest got = index.nearest_other(int(i));
      ASSERT_EQ(got.index, expected.index) << size << " " << i;
      ASSERT_EQ(got.squared_distance, expected.squared_distance);
    }
  }
  EXPECT_EQ(SurfaceIndex({{0, 0, 0}}).nearest_other(0).index, -1);
}

TEST(SurfaceIndex, EmptyFindsNothing) {
  const SurfaceIndex index({});
  EXPECT_EQ(index.size(), 0u);
  EXPECT_EQ(index.nearest({0, 0, 0}).index, -1);
}

// ---- refinement ---------------------------------------------------------------------------

Mesh box_mesh(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  Mesh m;
  for (int i = 0; i < 8; ++i) m.vertices.push_back({i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z()});
  m.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                 {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}

struct ApeScene {
  Mesh ape;  // metres
  SurfaceModel model;
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  std::vector<Eigen::Vector3f> points;  // camera frame: 350 of the ape, 150 of the floor and the box
};

// The ape (z up, standing on z = min z) seen from 0.75 m, 30 degrees above its floor.
const ApeScene& ape_scene() {
  static const ApeScene scene = [] {
    ApeScene s;
    s.ape = scaled_mesh(read_ply(test_data_dir() + "/lmo/models/obj_000001.ply"), 1e-3);
    s.model = sample_surface(s.ape, 3000, 1);
    const double elevation = std::numbers::pi / 6, azimuth = 0.7;
    const Eigen::Vector3d eye = 0.75 * Eigen::Vector3d(std::cos(elevation) * std::cos(azimuth),
                                                       std::cos(elevation) * std::sin(azimuth), std::sin(elevation));
    const Eigen::Vector3d forward = -eye.normalized(), right = forward.cross(Eigen::Vector3d::UnitZ()).normalized();
    s.R.row(0) = right, s.R.row(1) = forward.cross(right), s.R.row(2) = forward;
    s.t = -s.R * eye + Eigen::Vector3d(0.03, -0.02, 0);
    double min_z = 1e9;
    for (const auto& v : s.ape.vertices) min_z = std::min(min_z, v.z());
    Plane floor;
    floor.normal = s.R * Eigen::Vector3d::UnitZ();
    floor.offset = min_z + floor.normal.dot(s.t);
    const Mesh box = box_mesh({-0.03, 0.05, min_z}, {0.03, 0.10, min_z + 0.06});  // 1 cm beside the ape
    const CameraIntrinsics cam = linemod_camera();
    const auto ape_only = render_depth_float(cam, {{&s.ape, s.R, s.t}});
    const auto full = render_depth_float(cam, {{&s.ape, s.R, s.t}, {&box, s.R, s.t}}, &floor);
    // Object pixels: where the ape is the visible surface; outliers: anything else near it.
    std::vector<int> object, other;
    int u0 = cam.width, u1 = 0, v0 = cam.height, v1 = 0;
    for (int v = 0; v < cam.height; ++v)
      for (int u = 0; u < cam.width; ++u) {
        const size_t i = size_t(v) * cam.width + u;
        if (ape_only[i] > 0 && ape_only[i] == full[i]) {
          object.push_back(int(i));
          u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, v), v1 = std::max(v1, v);
        }
      }
    for (int v = std::max(0, v0 - 20); v <= std::min(cam.height - 1, v1 + 20); ++v)
      for (int u = std::max(0, u0 - 20); u <= std::min(cam.width - 1, u1 + 20); ++u) {
        const size_t i = size_t(v) * cam.width + u;
        if (full[i] > 0 && !(ape_only[i] > 0 && ape_only[i] == full[i])) other.push_back(int(i));
      }
    std::mt19937 rng(5);
    std::shuffle(object.begin(), object.end(), rng);
    std::shuffle(other.begin(), other.end(), rng);
    object.resize(350), other.resize(150);
    std::normal_distribution<double> noise(0.0, 0.0015);
    for (const auto* pixels : {&object, &other})
      for (const int i : *pixels) {
        const int u = i % cam.width, v = i / cam.width;
        const double z = full[size_t(i)] + noise(rng);
        s.points.push_back(Eigen::Vector3d((u - cam.cx) * z / cam.fx, (v - cam.cy) * z / cam.fy, z).cast<float>());
      }
    return s;
  }();
  return scene;
}

double angle_between(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}

double add_m(const SurfaceModel& model, const Eigen::Matrix3d& Ra, const Eigen::Vector3d& ta, const Eigen::Matrix3d& Rb,
             const Eigen::Vector3d& tb) {
  double sum = 0;
  for (const auto& p : model.points) sum += ((Ra * p.cast<double>() + ta) - (Rb * p.cast<double>() + tb)).norm();
  return sum / double(model.points.size());
}

constexpr double kDegree = std::numbers::pi / 180;

TEST(SurfaceIcp, RecoversThePoseFromPerturbedStarts) {
  const ApeScene& s = ape_scene();
  ASSERT_EQ(s.points.size(), 500u);
  const SurfaceIndex index(s.model.points);
  std::mt19937 rng(3);
  std::normal_distribution<double> gauss;
  for (int k = 0; k < 8; ++k) {
    // Half the starts at the full 10 degrees and 15 mm, half at random smaller offsets.
    const double scale = k < 4 ? 1.0 : std::uniform_real_distribution<double>(0.2, 1.0)(rng);
    const Eigen::Vector3d axis = Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng)).normalized();
    const Eigen::Vector3d shift = Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng)).normalized() * 0.015 * scale;
    const Eigen::Matrix3d R0 = Eigen::AngleAxisd(10 * kDegree * scale, axis).toRotationMatrix() * s.R;
    const Eigen::Vector3d t0 = s.t + shift;
    const IcpResult r = refine_pose(s.model, index, s.points, R0, t0, {});
    EXPECT_LT(angle_between(r.R, s.R), 1 * kDegree) << "start " << k;
    EXPECT_LT((r.t - s.t).norm(), 0.002) << "start " << k;
    EXPECT_LT(add_m(s.model, r.R, r.t, s.R, s.t), 0.002) << "start " << k;
    EXPECT_LE(r.iterations, 30);
    EXPECT_LT(r.residual_m, 0.003) << "start " << k;  // the 1.5 mm noise, trimmed
    EXPECT_GT(r.inlier_fraction, 0.6) << "start " << k;  // the 70 % on the ape, less a noisy tail
    EXPECT_NEAR((r.R.transpose() * r.R - Eigen::Matrix3d::Identity()).norm(), 0, 1e-12);
  }
}

TEST(SurfaceIcp, HalfTurnOffStaysFiniteAndScoresWorse) {
  const ApeScene& s = ape_scene();
  const SurfaceIndex index(s.model.points);
  const IcpResult good = refine_pose(s.model, index, s.points, s.R, s.t, {});
  // A half turn about the camera's vertical axis through the object's origin.
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const IcpResult bad = refine_pose(s.model, index, s.points, turn * s.R, s.t, {});
  EXPECT_TRUE(bad.R.allFinite() && bad.t.allFinite() && std::isfinite(bad.residual_m));
  EXPECT_GT(bad.residual_m, 1.3 * good.residual_m);
  EXPECT_LT(bad.inlier_fraction, good.inlier_fraction);
}

TEST(SurfaceIcp, FrontFacingPairsPullAPoseInFrontOfTheSurfaceBack) {
  // Started 4 cm nearer the camera than the truth, the model's back lies on the measured front:
  // pairing with any surface point fits it there, pairing only with the camera-facing side does not.
  const ApeScene& s = ape_scene();
  const SurfaceIndex index(s.model.points);
  const Eigen::Vector3d nearer = s.t * (1 - 0.04 / s.t.norm());
  IcpOptions o;
  o.max_distance_m = 0.06;
  o.front_facing_only = true;
  const IcpResult front = refine_pose(s.model, index, s.points, s.R, nearer, o);
  EXPECT_LT((front.t - s.t).norm(), 0.002);
  EXPECT_LT(angle_between(front.R, s.R), 1 * kDegree);
  o.front_facing_only = false;
  const IcpResult any = refine_pose(s.model, index, s.points, s.R, nearer, o);
  EXPECT_GT((any.t - s.t).norm(), 0.01);
}

TEST(SurfaceIcp, HuberAndTrimmingLimitThePullOfOffsetPoints) {
  // A box measured exactly, but for part of one face seen 15 mm too far out (within max_distance_m).
  const Mesh box = box_mesh({-0.04, -0.03, -0.02}, {0.04, 0.03, 0.02});
  const SurfaceModel model = sample_surface(box, 3000, 4);
  const SurfaceModel measured = sample_surface(box, 600, 5);
  const SurfaceIndex index(model.points);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.5, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(0.05, -0.02, 0.7);
  std::vector<Eigen::Vector3f> points;
  int offset_points = 0;
  for (size_t i = 0; i < measured.points.size(); ++i) {
    Eigen::Vector3d p = measured.points[i].cast<double>();
    if (measured.normals[i].x() > 0.5 && p.y() < 0) p.x() += 0.015, ++offset_points;
    points.push_back((R * p + t).cast<float>());
  }
  ASSERT_GT(offset_points, 20);
  const Eigen::Matrix3d R0 = Eigen::AngleAxisd(5 * kDegree, Eigen::Vector3d::UnitY()).toRotationMatrix() * R;
  const Eigen::Vector3d t0 = t + Eigen::Vector3d(0.005, 0, 0);
  // Untrimmed, Huber caps each offset point's pull (least squares lands about twice as far off).
  IcpOptions untrimmed;
  untrimmed.keep_fraction = 1;
  const IcpResult huber = refine_pose(model, index, points, R0, t0, untrimmed);
  EXPECT_LT((huber.t - t).norm(), 0.0023);
  EXPECT_LT(angle_between(huber.R, R), 2.7 * kDegree);
  // Trimmed, the offset points (5 %) are dropped and the fit is exact.
  const IcpResult trimmed = refine_pose(model, index, points, R0, t0, {});
  EXPECT_LT((trimmed.t - t).norm(), 0.0005);
  EXPECT_LT(angle_between(trimmed.R, R), 0.3 * kDegree);
}

TEST(SurfaceIcp, TooFewPointsReturnTheStartPose) {
  const ApeScene& s = ape_scene();
  const SurfaceIndex index(s.model.points);
  const Eigen::Matrix3d R0 = Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX()).toRotationMatrix() * s.R;
  const Eigen::Vector3d t0 = s.t + Eigen::Vector3d(0.004, 0, 0);
  for (const size_t count : {0u, 3u}) {
    const std::vector<Eigen::Vector3f> points(s.points.begin(), s.points.begin() + long(count));
    const IcpResult r = refine_pose(s.model, index, points, R0, t0, {});
    EXPECT_EQ(r.R, R0) << count;
    EXPECT_EQ(r.t, t0) << count;
    EXPECT_FALSE(r.converged);
    EXPECT_EQ(r.iterations, 0);
    EXPECT_TRUE(std::isfinite(r.residual_m) && std::isfinite(r.inlier_fraction));
  }
}

TEST(SurfaceIcp, SlidingOnAPlaneIsDegenerate) {
  // A flat square model and measured points on its plane: sliding in the plane and turning about
  // its normal leave every residual unchanged.
  SurfaceModel plane;
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 40; ++j) {
      plane.points.push_back({0.002f * float(i - 20), 0.002f * float(j - 20), 0});
      plane.normals.push_back({0, 0, 1});
    }
  const SurfaceIndex index(plane.points);
  std::vector<Eigen::Vector3f> points;
  for (int i = 0; i < 100; ++i) points.push_back({0.0005f * float(i % 10 * 7 - 30), 0.0005f * float(i / 10 * 7 - 30), 0.6f});
  const Eigen::Matrix3d R0 = Eigen::Matrix3d::Identity();
  const Eigen::Vector3d t0(0, 0, 0.601);
  const IcpResult r = refine_pose(plane, index, points, R0, t0, {});
  EXPECT_EQ(r.R, R0);
  EXPECT_EQ(r.t, t0);
  EXPECT_FALSE(r.converged);
}

TEST(SurfaceIcp, MismatchedModelAndIndexThrow) {
  const ApeScene& s = ape_scene();
  const SurfaceIndex partial(std::vector<Eigen::Vector3f>(s.model.points.begin(), s.model.points.begin() + 100));
  EXPECT_THROW(refine_pose(s.model, partial, s.points, s.R, s.t, {}), Error);
}

TEST(SurfaceIcp, NonFiniteScenePointsAreSkipped) {
  const ApeScene& s = ape_scene();
  const SurfaceIndex index(s.model.points);
  std::vector<Eigen::Vector3f> points = s.points;
  points[0] = Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
  points[1] = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity());
  const IcpResult r = refine_pose(s.model, index, points, s.R, s.t + Eigen::Vector3d(0.005, 0, 0), {});
  EXPECT_LT((r.t - s.t).norm(), 0.002);
  EXPECT_TRUE(r.R.allFinite());
}

}  // namespace
}  // namespace vkpose
