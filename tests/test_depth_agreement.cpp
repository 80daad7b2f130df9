// depth_agreement against the triangle z-buffer (src/io/depth_render.h) as the independent
// reference: the measured frames are the LM-O ape's mesh rendered with it (on a floor, behind a
// wall, alone), and the surfel rendering's pixel count is compared with the triangles'.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

#include "core/error.h"
#include "src/io/depth_render.h"
#include "src/io/ply_mesh.h"
#include "src/verify/depth_agreement.h"
#include "tests/surface_sampling.h"
#include "tests/linemod_camera.h"
#include "tests/test_data.h"

namespace vkpose {
namespace {

struct Ape {
  Mesh mesh;  // metres, z up, standing on z = min_z
  SurfaceModel model;
  double min_z = 0;
  AgreementOptions options;  // with the model's spacing
};

const Ape& ape() {
  static const Ape a = [] {
    Ape a;
    a.mesh = scaled_mesh(read_ply(test_data_dir() + "/lmo/models/obj_000001.ply"), 1e-3);
    a.model = sample_surface(a.mesh, 3000, 2);
    a.min_z = 1e9;
    for (const auto& v : a.mesh.vertices) a.min_z = std::min(a.min_z, v.z());
    a.options.surface_spacing_m = surface_point_spacing(a.model);
    return a;
  }();
  return a;
}

struct Pose {
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
};

// Seen from `distance`, 30 degrees above the floor; `shift` moves it in the camera frame.
Pose view(double distance, const Eigen::Vector3d& shift = Eigen::Vector3d::Zero()) {
  const double elevation = std::numbers::pi / 6, azimuth = 2.0;
  const Eigen::Vector3d eye = distance * Eigen::Vector3d(std::cos(elevation) * std::cos(azimuth),
                                                         std::cos(elevation) * std::sin(azimuth), std::sin(elevation));
  const Eigen::Vector3d forward = -eye.normalized(), right = forward.cross(Eigen::Vector3d::UnitZ()).normalized();
  Pose p;
  p.R.row(0) = right, p.R.row(1) = forward.cross(right), p.R.row(2) = forward;
  p.t = -p.R * eye + shift;
  return p;
}

MetricDepth frame(const CameraIntrinsics& cam, const std::vector<float>& z) {
  MetricDepth d;
  d.width = cam.width, d.height = cam.height, d.camera = cam, d.z = z;
  return d;
}

MetricDepth ape_on_floor(const CameraIntrinsics& cam, const Pose& p) {
  Plane floor;
  floor.normal = p.R * Eigen::Vector3d::UnitZ();
  floor.offset = ape().min_z + floor.normal.dot(p.t);
  return frame(cam, render_depth_float(cam, {{&ape().mesh, p.R, p.t}}, &floor));
}

int covered_pixels(const std::vector<float>& z) {
  return int(std::count_if(z.begin(), z.end(), [](float d) { return d > 0; }));
}

void expect_consistent(const DepthAgreement& a) {
  EXPECT_EQ(a.agree + a.free_space + a.occluded + a.unmeasured, a.rendered);
  EXPECT_TRUE(std::isfinite(a.score) && std::isfinite(a.visible_fraction));
}

TEST(DepthAgreement, SpacingEstimateMatchesTheSampledArea) {
  const double expected = std::sqrt(mesh_area(ape().mesh) / 3000);
  EXPECT_NEAR(ape().options.surface_spacing_m, expected, 0.1 * expected);
}

TEST(DepthAgreement, TruePoseOnTheFloorAgrees) {
  const Pose p = view(1.0, {0.02, 0.01, 0});
  const DepthAgreement a = depth_agreement(ape().model, p.R, p.t, ape_on_floor(linemod_camera(), p), ape().options);
  expect_consistent(a);
  EXPECT_GT(a.rendered, 500);
  EXPECT_GE(a.score, 0.9);
  EXPECT_GE(a.visible_fraction, 0.9);
}

TEST(DepthAgreement, PushedTowardTheCameraSeesFreeSpace) {
  const Pose p = view(1.0);
  const MetricDepth measured = ape_on_floor(linemod_camera(), p);
  const Eigen::Vector3d nearer = p.t * (1 - 0.03 / p.t.norm());  // 3 cm along the viewing ray
  const DepthAgreement a = depth_agreement(ape().model, p.R, nearer, measured, ape().options);
  expect_consistent(a);
  EXPECT_GT(a.rendered, 500);
  EXPECT_LE(a.score, 0.3);
  EXPECT_GT(a.free_space, a.agree);
}

TEST(DepthAgreement, BehindAWallIsOccluded) {
  const CameraIntrinsics cam = linemod_camera();
  const Pose p = view(1.0);
  Plane wall;  // fronto-parallel, 15 cm in front of the object's origin
  wall.offset = p.t.z() - 0.15;
  const MetricDepth measured = frame(cam, render_depth_float(cam, {{&ape().mesh, p.R, p.t}}, &wall));
  const DepthAgreement a = depth_agreement(ape().model, p.R, p.t, measured, ape().options);
  expect_consistent(a);
  EXPECT_GT(a.rendered, 500);
  EXPECT_EQ(a.occluded, a.rendered);
  EXPECT_EQ(a.score, 0);
  EXPECT_EQ(a.visible_fraction, 0);
}

TEST(DepthAgreement, CoverageMatchesTheTriangleRendererAcrossDistances) {
  const CameraIntrinsics cam = linemod_camera();
  for (const double distance : {0.6, 1.0, 1.4}) {
    const Pose p = view(distance, {-0.05, 0.03, 0});
    const std::vector<float> alone = render_depth_float(cam, {{&ape().mesh, p.R, p.t}});
    const int expected = covered_pixels(alone);
    const DepthAgreement a = depth_agreement(ape().model, p.R, p.t, frame(cam, alone), ape().options);
    expect_consistent(a);
    EXPECT_NEAR(a.rendered, expected, 0.2 * expected) << distance;
    // The same pixels at the same depth, but for the rim the triangles leave empty (unmeasured)
    // and a few disc edges that reach past a depth step onto a farther part.
    EXPECT_GE(a.agree, 0.85 * a.rendered) << distance;
    EXPECT_LE(a.occluded + a.free_space, 0.02 * a.rendered) << distance;
  }
}

TEST(DepthAgreement, HalfOutOfTheImageCountsOnlyInImagePixels) {
  const CameraIntrinsics cam = linemod_camera();
  const Pose inside = view(1.0);
  // The object's origin on the image's left edge (u = 0).
  const Pose edge{inside.R, {-cam.cx * inside.t.z() / cam.fx, inside.t.y(), inside.t.z()}};
  const int whole = covered_pixels(render_depth_float(cam, {{&ape().mesh, inside.R, inside.t}}));
  const std::vector<float> alone = render_depth_float(cam, {{&ape().mesh, edge.R, edge.t}});
  const int expected = covered_pixels(alone);
  ASSERT_LT(expected, 0.7 * whole);
  ASSERT_GT(expected, 0.3 * whole);
  const DepthAgreement a = depth_agreement(ape().model, edge.R, edge.t, frame(cam, alone), ape().options);
  expect_consistent(a);
  EXPECT_NEAR(a.rendered, expected, 0.2 * expected);
}

TEST(DepthAgreement, OutlineStepsBackOnTheFloorButNotOnALargerSurface) {
  const CameraIntrinsics cam = linemod_camera();
  const Pose p = view(1.0);
  // On the floor, the floor behind is farther than the object's outline except where it rests.
  const DepthAgreement on_floor = depth_agreement(ape().model, p.R, p.t, ape_on_floor(cam, p), ape().options);
  EXPECT_GT(on_floor.outline_edges, 50);
  EXPECT_GE(on_floor.outline_fraction, 0.6);
  // The same pose whose surface is part of a larger one: the ape's own rendering dilated by 12
  // pixels, every added pixel at the depth of the nearest outline pixel (the surface goes on).
  std::vector<float> z = render_depth_float(cam, {{&ape().mesh, p.R, p.t}});
  for (int pass = 0; pass < 12; ++pass) {
    std::vector<float> grown = z;
    for (int v = 1; v + 1 < cam.height; ++v)
      for (int u = 1; u + 1 < cam.width; ++u) {
        float& g = grown[size_t(v) * cam.width + u];
        if (g > 0) continue;
        for (const auto& [du, dv] : {std::pair{1, 0}, std::pair{-1, 0}, std::pair{0, 1}, std::pair{0, -1}})
          if (const float n = z[size_t(v + dv) * cam.width + u + du]; n > 0) g = n;
      }
    z = std::move(grown);
  }
  const DepthAgreement embedded = depth_agreement(ape().model, p.R, p.t, frame(cam, z), ape().options);
  expect_consistent(embedded);
  EXPECT_GE(embedded.score, 0.9);  // the inside agrees as well as before
  EXPECT_GT(embedded.outline_continued, 50);
  EXPECT_LE(embedded.outline_fraction, 0.2);
}

TEST(DepthAgreement, InImageFractionIsTheShareOfTheFacingSurfaceInsideTheImage) {
  const CameraIntrinsics cam = linemod_camera();
  const Pose inside = view(1.0);
  EXPECT_EQ(depth_agreement(ape().model, inside.R, inside.t, ape_on_floor(cam, inside), ape().options).in_image_fraction, 1.0);
  const Pose edge{inside.R, {-cam.cx * inside.t.z() / cam.fx, inside.t.y(), inside.t.z()}};  // centred on u = 0
  const double f = depth_agreement(ape().model, edge.R, edge.t, ape_on_floor(cam, edge), ape().options).in_image_fraction;
  EXPECT_GT(f, 0.3);
  EXPECT_LT(f, 0.7);
  const Pose outside{inside.R, {-3 * cam.cx * inside.t.z() / cam.fx, inside.t.y(), inside.t.z()}};
  EXPECT_EQ(depth_agreement(ape().model, outside.R, outside.t, ape_on_floor(cam, inside), ape().options).in_image_fraction, 0.0);
}

TEST(DepthAgreement, TinyImagesDoNotCrash) {
  for (const auto& [w, h] : {std::pair{1, 1}, std::pair{161, 119}}) {
    CameraIntrinsics cam = linemod_camera();
    cam.width = w, cam.height = h, cam.cx = (w - 1) / 2.0, cam.cy = (h - 1) / 2.0;
    const Pose p = view(1.0);
    const std::vector<float> alone = render_depth_float(cam, {{&ape().mesh, p.R, p.t}});
    const DepthAgreement a = depth_agreement(ape().model, p.R, p.t, frame(cam, alone), ape().options);
    expect_consistent(a);
    EXPECT_LE(a.rendered, w * h);
    EXPECT_NEAR(a.rendered, covered_pixels(alone), 0.2 * covered_pixels(alone) + 1) << w << "x" << h;
  }
}

TEST(DepthAgreement, BackFacingPointsAreNotRendered) {
  // A square grid patch 1 m ahead, its normals toward the camera or away from it.
  SurfaceModel patch;
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 20; ++j) {
      patch.points.push_back({0.002f * float(i - 10), 0.002f * float(j - 10), 0});
      patch.normals.push_back({0, 0, -1});
    }
  const CameraIntrinsics cam = linemod_camera();
  const MetricDepth measured = frame(cam, std::vector<float>(size_t(cam.width) * cam.height, 1.0f));
  const Eigen::Vector3d t(0, 0, 1);
  AgreementOptions o;
  o.surface_spacing_m = 0.002;  // the grid's (the random-sampling estimate would double it)
  const DepthAgreement facing = depth_agreement(patch, Eigen::Matrix3d::Identity(), t, measured, o);
  const double side_m = 0.038 + 2 * 0.002;  // the points' extent and a disc radius either side
  const double expected = side_m * cam.fx * side_m * cam.fy;
  EXPECT_NEAR(facing.rendered, expected, 0.1 * expected);
  EXPECT_EQ(facing.agree, facing.rendered);
  for (auto& n : patch.normals) n = -n;
  EXPECT_EQ(depth_agreement(patch, Eigen::Matrix3d::Identity(), t, measured, o).rendered, 0);
}

TEST(DepthAgreement, DegeneratePosesAndFramesAreHandled) {
  const CameraIntrinsics cam = linemod_camera();
  const Pose p = view(1.0);
  const MetricDepth measured = ape_on_floor(cam, p);
  const auto behind = depth_agreement(ape().model, p.R, -p.t, measured, ape().options);
  EXPECT_EQ(behind.rendered, 0);
  EXPECT_EQ(behind.score, 0);
  const Eigen::Vector3d nan_t = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  EXPECT_EQ(depth_agreement(ape().model, p.R, nan_t, measured, ape().options).rendered, 0);
  EXPECT_EQ(depth_agreement(SurfaceModel{}, p.R, p.t, measured, ape().options).rendered, 0);
  MetricDepth wrong = measured;
  wrong.z.pop_back();
  EXPECT_THROW(depth_agreement(ape().model, p.R, p.t, wrong, ape().options), Error);
  SurfaceModel unpaired = ape().model;
  unpaired.normals.pop_back();
  EXPECT_THROW(depth_agreement(unpaired, p.R, p.t, measured, ape().options), Error);
}

}  // namespace
}  // namespace vkpose
