// Support planes and object proposals against scenes whose truth is known by construction:
// synthetic point sets for the plane fit, and LM-O meshes posed on a rendered floor (the
// project's z-buffer renderer, LineMod camera, sensor noise and holes) for the proposals. An
// object's true centre is its pose's t plus R times the centre of its bounding box from
// models_info.json; the floor is the plane handed to the renderer.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>

#include "core/error.h"
#include "src/io/depth_render.h"
#include "src/io/ply_mesh.h"
#include "src/proposals/object_proposals.h"
#include "src/proposals/support_plane.h"
#include "src/scene/metric_depth.h"
#include "tests/linemod_camera.h"
#include "tests/test_data.h"

namespace vkpose {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180;

// ---------------------------------------------------------------- support plane, synthetic points

// `n_plane` noisy points on normal·X + offset = 0 within a square of half-width 0.6 m around the
// foot of the camera's z axis, and `n_out` points scattered uniformly in front of it.
std::vector<Eigen::Vector3f> points_on_plane(const Eigen::Vector3d& normal, double offset, int n_plane, int n_out,
                                             double sigma, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(-1, 1);
  std::normal_distribution<double> noise(0, sigma);
  const Eigen::Vector3d a = normal.unitOrthogonal(), b = normal.cross(a);
  const Eigen::Vector3d foot = -offset * normal;
  std::vector<Eigen::Vector3f> points;
  for (int i = 0; i < n_plane; ++i)
    points.push_back((foot + 0.6 * unit(rng) * a + 0.6 * unit(rng) * b + noise(rng) * normal).cast<float>());
  for (int i = 0; i < n_out; ++i)
    points.push_back(Eigen::Vector3d(0.5 * unit(rng), 0.5 * unit(rng), 0.9 + 0.3 * unit(rng)).cast<float>());
  std::shuffle(points.begin(), points.end(), rng);
  return points;
}

double angle_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

TEST(SupportPlane, RecoversATiltedPlaneAmongOutliers) {
  const Eigen::Vector3d normal = Eigen::Vector3d(0.1, -0.6, -0.8).normalized();  // toward the camera
  const double offset = 1.1;
  const auto points = points_on_plane(normal, offset, 6000, 4000, 0.002, 7);
  const auto plane = fit_support_plane(points, PlaneFitOptions{});
  ASSERT_TRUE(plane);
  EXPECT_LT(angle_between(plane->normal, normal), 0.5 * kDeg);
  EXPECT_NEAR(plane->offset, offset, 0.001);
  EXPECT_GT(plane->offset, 0);
  EXPECT_NEAR(plane->inliers, 6000, 200);  // a few outliers fall into the band
  EXPECT_NEAR(plane->minor_spread_m, 1.2 / std::sqrt(12.0), 0.02);
  EXPECT_GT(plane->distance(Eigen::Vector3d::Zero()), 0);  // the camera is on the positive side
}

TEST(SupportPlane, DeterministicForASeedAndOrientedTowardTheCamera) {
  const Eigen::Vector3d away = Eigen::Vector3d(0, 0.5, 1).normalized();  // given pointing away
  const auto points = points_on_plane(-away, 0.9, 3000, 3000, 0.002, 3);
  PlaneFitOptions o;
  o.seed = 11;
  const auto a = fit_support_plane(points, o), b = fit_support_plane(points, o);
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->normal, b->normal);
  EXPECT_EQ(a->offset, b->offset);
  EXPECT_EQ(a->inliers, b->inliers);
  EXPECT_LT(angle_between(a->normal, -away), 0.5 * kDeg);
  EXPECT_NEAR(a->offset, 0.9, 0.001);
}

TEST(SupportPlane, NoPlaneInAScatteredCloudOrTooFewPoints) {
  const auto scattered = points_on_plane(Eigen::Vector3d::UnitZ() * -1, 2.0, 0, 5000, 0, 5);
  EXPECT_FALSE(fit_support_plane(scattered, PlaneFitOptions{}));
  EXPECT_FALSE(fit_support_plane({}, PlaneFitOptions{}));
  EXPECT_FALSE(fit_support_plane({{0, 0, 1}, {0.1f, 0, 1}}, PlaneFitOptions{}));
  EXPECT_FALSE(fit_support_plane(std::vector<Eigen::Vector3f>(100, Eigen::Vector3f(0, 0, 1)), PlaneFitOptions{}));
}

TEST(SupportPlane, InlierBandGrowsQuadraticallyBeyondTheReferenceDepth) {
  const PlaneFitOptions o;
  EXPECT_DOUBLE_EQ(inlier_band(o, 0.5), 0.006);
  EXPECT_DOUBLE_EQ(inlier_band(o, 1.0), 0.006);
  EXPECT_DOUBLE_EQ(inlier_band(o, 2.0), 0.024);
}

// ---------------------------------------------------------------- rendered LM-O scenes

struct ObjectInfo {  // models_info.json, mm
  int id;
  double diameter;
  Eigen::Vector3d min, size;
  Eigen::Vector3d box_centre() const { return min + size / 2; }
};

const std::vector<ObjectInfo>& lmo_objects() {
  static const std::vector<ObjectInfo> objects = {
      {1, 102.099, {-37.9343, -38.7996, -45.8845}, {75.8686, 77.5992, 91.769}},
      {5, 201.404, {-50.3958, -90.8979, -96.867}, {100.792, 181.796, 193.734}},
      {6, 154.546, {-33.5054, -63.8165, -58.7283}, {67.0107, 127.633, 117.457}},
      {8, 261.472, {-114.738, -37.7357, -104.001}, {229.476, 75.4714, 208.002}},
      {9, 108.999, {-52.2146, -38.7038, -42.8485}, {104.429, 77.4076, 85.697}},
      {10, 164.628, {-75.0923, -53.5375, -34.6207}, {150.185, 107.075, 69.2414}},
      {11, 175.889, {-18.3605, -38.933, -86.4079}, {36.7211, 77.866, 172.816}},
      {12, 145.543, {-50.4439, -54.2485, -45.4}, {100.888, 108.497, 90.8}},
  };
  return objects;
}

const ObjectInfo& info(int id) {
  for (const ObjectInfo& o : lmo_objects())
    if (o.id == id) return o;
  throw Error("no LM-O object " + std::to_string(id));
}

const Mesh& mesh(int id) {
  static std::map<int, Mesh> meshes;
  auto it = meshes.find(id);
  if (it == meshes.end()) {
    char name[64];
    std::snprintf(name, sizeof name, "/lmo/models/obj_%06d.ply", id);
    it = meshes.emplace(id, read_ply(test_data_dir() + name)).first;
  }
  return it->second;
}

constexpr int kApe = 1;
const double kApeDiameterM = info(kApe).diameter / 1000;

// A camera `height_mm` above a floor, looking down at `pitch` below the horizon. The floor's
// points satisfy up·X = -height_mm (camera frame): the renderer's Plane{up, -height_mm}, and the
// SupportPlane{up, height_mm / 1000} in metres.
struct Floor {
  Eigen::Vector3d up;
  double height_mm;
  Floor(double pitch, double h) : up(0, -std::cos(pitch), -std::sin(pitch)), height_mm(h) {}
  Plane plane() const { return {up, -height_mm}; }
  // Where pixel (u, v)'s ray meets the floor.
  Eigen::Vector3d at_pixel(const CameraIntrinsics& c, double u, double v) const {
    const Eigen::Vector3d ray((u - c.cx) / c.fx, (v - c.cy) / c.fy, 1);
    return ray * (-height_mm / up.dot(ray));
  }
  // Unit directions in the floor: `across` is the camera's x axis, `toward` points at the
  // camera's foot.
  Eigen::Vector3d across() const { return (Eigen::Vector3d::UnitX() - up.x() * up).normalized(); }
  Eigen::Vector3d toward(const Eigen::Vector3d& from) const {
    const Eigen::Vector3d d = -height_mm * up - from;
    return (d - d.dot(up) * up).normalized();
  }
};

struct Placed {
  int id;
  Eigen::Matrix3d R;  // model -> camera
  Eigen::Vector3d t;  // mm
  Eigen::Vector3d centre_m() const { return (t + R * info(id).box_centre()) / 1000; }
};

// Object `id` with camera-frame rotation R, moved so its lowest vertex touches the floor at
// `foot` (a floor point under the object).
Placed stand_on_floor(int id, const Eigen::Matrix3d& R, const Floor& floor, const Eigen::Vector3d& foot) {
  double lowest = INFINITY;
  for (const Eigen::Vector3d& v : mesh(id).vertices) lowest = std::min(lowest, floor.up.dot(R * v));
  const Eigen::Vector3d box = R * info(id).box_centre();
  Eigen::Vector3d t = foot - (box - box.dot(floor.up) * floor.up);  // box centre straight above `foot`
  t += (-floor.height_mm - lowest - floor.up.dot(t)) * floor.up;
  return {id, R, t};
}

// A rotation that keeps the floor's up axis as the object's chosen "up" axis, turned about it
// by `yaw`, tilted a little: objects standing in varied ways.
Eigen::Matrix3d standing_rotation(const Floor& floor, int up_axis, double yaw, double tilt) {
  Eigen::Matrix3d world;  // world axes (x across, y, z up) in the camera frame
  world.col(0) = floor.across();
  world.col(2) = floor.up;
  world.col(1) = floor.up.cross(floor.across());
  Eigen::Matrix3d model_up;  // the cyclic axis permutation taking model axis up_axis to z
  for (int k = 0; k < 3; ++k) model_up.col(k) = Eigen::Vector3d::Unit((k + 2 - up_axis) % 3);
  return world * Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
         Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitX()).toRotationMatrix() * model_up;
}

struct Scene {
  CameraIntrinsics camera = linemod_camera();
  std::optional<Plane> floor;
  std::vector<Placed> objects;
  std::vector<PosedMesh> posed() const {
    std::vector<PosedMesh> p;
    for (const Placed& o : objects) p.push_back({&mesh(o.id), o.R, o.t});
    return p;
  }
  // The share of each object's own silhouette that the scene shows.
  std::vector<double> visible_share() const {
    const std::vector<float> all = render_depth_float(camera, posed(), floor ? &*floor : nullptr);
    std::vector<double> share;
    for (const Placed& o : objects) {
      const std::vector<float> alone = render_depth_float(camera, {{&mesh(o.id), o.R, o.t}});
      int own = 0, seen = 0;
      for (size_t i = 0; i < all.size(); ++i)
        if (alone[i] > 0) ++own, seen += std::abs(all[i] - alone[i]) < 1e-3f;
      share.push_back(own ? double(seen) / own : 0.0);
    }
    return share;
  }
  MetricDepth depth(uint32_t noise_seed) const {
    SensorNoise noise;
    noise.sigma = 1.0, noise.dropout = 0.03, noise.holes = 8, noise.max_depth = 3500, noise.seed = noise_seed;
    const DepthImage d = render_depth(camera, posed(), floor ? &*floor : nullptr, noise);
    return metric_depth(d.data, d.width, d.height, 0.001, camera);
  }
};

ProposalOptions ape_options(int max_proposals = 4) {
  ProposalOptions o;
  o.diameter_m = kApeDiameterM;
  o.max_proposals = max_proposals;
  return o;
}

// Rank (0 = best) of the first proposal within 0.3 diameters of `truth`, -1 if none.
int rank_of(const Proposals& p, const Eigen::Vector3d& truth, double diameter_m) {
  for (size_t i = 0; i < p.objects.size(); ++i)
    if ((p.objects[i].centre - truth).norm() < 0.3 * diameter_m) return int(i);
  return -1;
}

// Ape at the middle, the cat touching it on its right, the can in front of it hiding part of
// it, the hole puncher apart on the left, all on a floor seen from 600 mm up at 35°.
const Floor kFixedFloor(35 * kDeg, 600);

Scene fixed_scene() {
  Scene s;
  const Floor& floor = kFixedFloor;
  s.floor = floor.plane();
  const Eigen::Vector3d ape_foot = floor.at_pixel(s.camera, 330, 260);
  const Eigen::Vector3d across = floor.across(), toward = floor.toward(ape_foot);
  s.objects.push_back(stand_on_floor(1, standing_rotation(floor, 1, 0.4, 0.1), floor, ape_foot));
  s.objects.push_back(stand_on_floor(6, standing_rotation(floor, 1, 2.0, 0.0), floor, ape_foot + 110 * across));
  s.objects.push_back(
      stand_on_floor(5, standing_rotation(floor, 2, -0.7, 0.0), floor, ape_foot + 170 * toward - 70 * across));
  s.objects.push_back(stand_on_floor(12, standing_rotation(floor, 2, 1.1, 0.0), floor, ape_foot - 280 * across));
  return s;
}

TEST(ObjectProposals, FindsTheFloorAndEveryVisibleObjectInAFixedScene) {
  const Scene s = fixed_scene();
  const std::vector<double> visible = s.visible_share();
  std::printf("[ visible ] ape %.2f cat %.2f can %.2f hole puncher %.2f\n", visible[0], visible[1], visible[2], visible[3]);
  ASSERT_GT(visible[0], 0.3);  // the can hides part of the ape, not most of it
  ASSERT_LT(visible[0], 0.9);
  const Proposals p = propose_objects(s.depth(1), ape_options(8));
  ASSERT_FALSE(p.planes.empty());
  EXPECT_LT(angle_between(p.planes[0].normal, kFixedFloor.up), 1 * kDeg);
  EXPECT_NEAR(p.planes[0].offset, kFixedFloor.height_mm / 1000, 0.003);
  for (size_t i = 0; i < s.objects.size(); ++i) {
    if (visible[i] < 0.3) continue;
    const double d = info(s.objects[i].id).diameter / 1000;
    EXPECT_GE(rank_of(p, s.objects[i].centre_m(), d), 0) << "object " << s.objects[i].id;
  }
  EXPECT_GE(rank_of(p, s.objects[0].centre_m(), kApeDiameterM), 0);
  EXPECT_LT(rank_of(p, s.objects[0].centre_m(), kApeDiameterM), 4);  // the ape in the top 4
  for (const ObjectProposal& o : p.objects) {
    EXPECT_NEAR(o.pixel.x(), s.camera.fx * o.centre.x() / o.centre.z() + s.camera.cx, 1e-9);
    EXPECT_GT(o.support, 0);
  }
  for (size_t i = 1; i < p.objects.size(); ++i) EXPECT_GE(p.objects[i - 1].score, p.objects[i].score);
}

TEST(ObjectProposals, FloorOnlyAndEmptyFramesGiveNoProposals) {
  Scene floor_only;
  floor_only.floor = Floor(40 * kDeg, 800).plane();
  const Proposals p = propose_objects(floor_only.depth(2), ape_options());
  EXPECT_EQ(p.planes.size(), 1u);
  EXPECT_TRUE(p.objects.empty());

  const Proposals empty = propose_objects(Scene{}.depth(3), ape_options());
  EXPECT_TRUE(empty.planes.empty());
  EXPECT_TRUE(empty.objects.empty());

  // A sparse frame: a few hundred scattered measurements.
  MetricDepth sparse = Scene{}.depth(3);
  std::mt19937 rng(4);
  for (int i = 0; i < 300; ++i) sparse.z[rng() % sparse.z.size()] = 0.5f + float(rng() % 2000) / 1000;
  EXPECT_TRUE(propose_objects(sparse, ape_options()).objects.empty());
}

TEST(ObjectProposals, FindsObjectsWithNoSupportingPlane) {
  Scene s;  // three objects in mid-air, turned arbitrarily
  s.objects.push_back({1, Eigen::AngleAxisd(1.0, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix(), {-40, 20, 800}});
  s.objects.push_back({9, Eigen::AngleAxisd(2.0, Eigen::Vector3d(0, 1, 1).normalized()).toRotationMatrix(), {160, -30, 900}});
  s.objects.push_back({6, Eigen::AngleAxisd(-1.0, Eigen::Vector3d(1, 0, 1).normalized()).toRotationMatrix(), {-250, 40, 950}});
  const Proposals mid_air = propose_objects(s.depth(5), ape_options());
  EXPECT_TRUE(mid_air.planes.empty());
  for (const Placed& o : s.objects)
    EXPECT_GE(rank_of(mid_air, o.centre_m(), info(o.id).diameter / 1000), 0) << "object " << o.id;

  s.floor = Plane{Eigen::Vector3d(0.1, 0, -1).normalized(), -2500 / Eigen::Vector3d(0.1, 0, -1).norm()};  // far wall
  const Proposals walled = propose_objects(s.depth(6), ape_options());
  ASSERT_EQ(walled.planes.size(), 1u);
  EXPECT_LT(angle_between(walled.planes[0].normal, Eigen::Vector3d(0.1, 0, -1).normalized()), 1 * kDeg);
  for (const Placed& o : s.objects)
    EXPECT_GE(rank_of(walled, o.centre_m(), info(o.id).diameter / 1000), 0) << "object " << o.id;
}

// Seeded scenes: the ape somewhere near the image centre on a floor, 2-4 other LM-O objects,
// each touching it, standing in front of it (at most one) or apart.
Scene random_scene(uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0, 1);
  Scene s;
  const Floor floor((35 + 30 * unit(rng)) * kDeg, 600 + 300 * unit(rng));
  s.floor = floor.plane();
  const Eigen::Vector3d ape_foot = floor.at_pixel(s.camera, s.camera.cx + 240 * (unit(rng) - 0.5),
                                                  s.camera.cy + 160 * (unit(rng) - 0.5));
  const Eigen::Vector3d across = floor.across(), toward = floor.toward(ape_foot), away = floor.up.cross(across);
  auto random_standing = [&] {
    return standing_rotation(floor, int(rng() % 3), 2 * 3.14159265 * unit(rng), 0.3 * (unit(rng) - 0.5));
  };
  s.objects.push_back(stand_on_floor(kApe, random_standing(), floor, ape_foot));
  std::vector<int> others = {5, 6, 8, 9, 10, 11, 12};
  std::shuffle(others.begin(), others.end(), rng);
  others.resize(2 + rng() % 3);
  bool occluder_placed = false;
  for (int id : others) {
    const double reach = (info(kApe).diameter + info(id).diameter) / 2;
    const double angle = 2 * 3.14159265 * unit(rng);
    const Eigen::Vector3d direction = std::cos(angle) * across + std::sin(angle) * away;
    Eigen::Vector3d foot;
    const double kind = unit(rng);
    if (!occluder_placed && kind < 0.35) {  // in front, shifted sideways: hides part of the ape
      occluder_placed = true;
      foot = ape_foot + (reach * (0.9 + 0.6 * unit(rng))) * toward + (reach * (unit(rng) - 0.5)) * across;
    } else if (kind < 0.7) {  // touching
      foot = ape_foot + reach * (0.7 + 0.2 * unit(rng)) * direction;
    } else {  // apart
      foot = ape_foot + reach * (1.3 + 1.2 * unit(rng)) * direction;
    }
    s.objects.push_back(stand_on_floor(id, random_standing(), floor, foot));
  }
  return s;
}

TEST(ObjectProposals, ApeInTheTopFourOfSeededClutteredScenes) {
  int scenes = 0, found = 0;
  std::vector<int> ranks;
  for (uint32_t seed = 1; scenes < 20; ++seed) {
    const Scene s = random_scene(seed);
    if (s.visible_share()[0] < 0.2) continue;  // hidden beyond what the brief asks
    ++scenes;
    const int rank = rank_of(propose_objects(s.depth(seed), ape_options()), s.objects[0].centre_m(), kApeDiameterM);
    ranks.push_back(rank);
    if (rank < 0) std::printf("[ ape missed ] seed %u\n", seed);
    found += rank >= 0;
  }
  std::string listed;
  for (int r : ranks) listed += " " + std::to_string(r);
  std::printf("[ ape ranks ] %d of %d scenes in the top 4; ranks (-1 = missed):%s\n", found, scenes, listed.c_str());
  // 19 of 20 with GCC's build; clang's (the sanitizer tree) misses seed 7 as well, a scene whose
  // ranking sits on an edge: 18 is what both builds keep.
  EXPECT_GE(found, 18);
}

TEST(ObjectProposals, AwkwardSizesAndBadArguments) {
  const Floor floor(45 * kDeg, 700);
  for (const auto& [w, h] : std::vector<std::pair<int, int>>{{641, 479}, {160, 120}, {1, 1}, {0, 0}}) {
    Scene s;
    s.camera = linemod_camera(std::max(w, 1), std::max(h, 1));
    s.camera.cx = w / 2.0, s.camera.cy = h / 2.0;
    s.floor = floor.plane();
    s.objects.push_back(stand_on_floor(kApe, standing_rotation(floor, 1, 0, 0), floor, floor.at_pixel(s.camera, w / 2.0, h / 2.0)));
    MetricDepth d = s.depth(9);
    if (w == 0) d.width = d.height = 0, d.z.clear();
    for (int stride : {1, 2, 3}) {
      ProposalOptions o = ape_options();
      o.pixel_stride = stride;
      const Proposals p = propose_objects(d, o);
      for (const ObjectProposal& k : p.objects) {
        EXPECT_TRUE(k.centre.allFinite() && k.pixel.allFinite() && std::isfinite(k.score)) << w << "x" << h;
      }
      if (w == 641) {
        EXPECT_EQ(rank_of(p, s.objects[0].centre_m(), kApeDiameterM), 0) << "stride " << stride;
      }
    }
  }
  const MetricDepth d = Scene{}.depth(1);
  ProposalOptions o = ape_options();
  o.diameter_m = 0;
  EXPECT_THROW(propose_objects(d, o), Error);
  o.diameter_m = -0.1;
  EXPECT_THROW(propose_objects(d, o), Error);
  o.diameter_m = NAN;
  EXPECT_THROW(propose_objects(d, o), Error);
  MetricDepth wrong = d;
  wrong.z.pop_back();
  EXPECT_THROW(propose_objects(wrong, ape_options()), Error);
  wrong = d;
  wrong.width = 639;
  EXPECT_THROW(propose_objects(wrong, ape_options()), Error);
}

}  // namespace
}  // namespace vkpose
