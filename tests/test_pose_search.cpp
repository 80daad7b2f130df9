// The CPU tail of a whole frame (PoseSearch::finish) on a multi-object (YCB-style) model: two
// LM-O objects rendered on a floor by the triangle z-buffer (src/io/depth_render.h, the
// independent reference), network outputs made to vote for chosen poses, and the search's
// hypotheses, refinement and verification judged against the rendered truth.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <random>

#include "core/error.h"
#include "src/io/depth_render.h"
#include "src/io/ply_mesh.h"
#include "src/pipeline/input_plan.h"
#include "src/pipeline/pose_hypotheses.h"
#include "src/pipeline/pose_search.h"
#include "tests/surface_sampling.h"
#include "tests/linemod_camera.h"
#include "tests/test_data.h"

namespace vkpose {
namespace {

constexpr double kPi = std::numbers::pi;

struct Object {
  Mesh mesh;  // metres
  ObjectInfo info;
  SurfaceModel surface;
  double min_z = 0;
};

// LM-O object `id` as class `class_index`: keypoints = the corners of its bounding box, the
// centre = the box's centre (a stand-in for the FPS keypoints; any 8 points fix a pose).
Object lmo_object(int id, int class_index, const std::string& name) {
  Object o;
  char file[32];
  std::snprintf(file, sizeof file, "/lmo/models/obj_%06d.ply", id);
  o.mesh = scaled_mesh(read_ply(test_data_dir() + file), 1e-3);
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
  for (const auto& v : o.mesh.vertices) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
  o.min_z = lo.z();
  o.info.name = name, o.info.id = id, o.info.class_index = class_index;
  for (int i = 0; i < 8; ++i) o.info.keypoints.push_back({i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z()});
  const Eigen::Vector3d c = (lo + hi) / 2;
  o.info.center = {c.x(), c.y(), c.z()};
  o.info.diameter = (hi - lo).norm();
  o.surface = sample_surface(o.mesh, 3000, uint32_t(id));
  return o;
}

struct Placed {
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
};

// Standing on the floor z = 0 (world, z up) at (x, y) turned by `yaw`, seen by a camera 0.9 m
// away looking down at 35 degrees.
struct Scene {
  Eigen::Matrix3d Rcw;  // world -> camera
  Eigen::Vector3d tcw;
  Placed place(const Object& o, double x, double y, double yaw) const {
    const Eigen::Matrix3d Rw = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    return {Rcw * Rw, Rcw * Eigen::Vector3d(x, y, -o.min_z) + tcw};
  }
  Plane floor() const {
    Plane p;
    p.normal = Rcw * Eigen::Vector3d::UnitZ();
    p.offset = p.normal.dot(tcw);
    return p;
  }
};

Scene camera_scene() {
  const double elevation = 35 * kPi / 180;
  const Eigen::Vector3d eye(0, -0.9 * std::cos(elevation), 0.9 * std::sin(elevation));
  const Eigen::Vector3d forward = -eye.normalized(), right = forward.cross(Eigen::Vector3d::UnitZ()).normalized();
  Scene s;
  s.Rcw.row(0) = right, s.Rcw.row(1) = forward.cross(right), s.Rcw.row(2) = forward;
  s.tcw = -s.Rcw * eye;
  return s;
}

// Network outputs that vote exactly for `poses[i]` of `objects[i]` on the measured points near
// each object (label i's class), the rest background: what a perfect network would give.
HeadOutputs voting_heads(const MetricDepth& scene, const std::vector<const Object*>& objects, const std::vector<Placed>& truth,
                         const std::vector<Placed>& votes, int n_classes) {
  HeadOutputs h;
  h.n_classes = n_classes, h.n_kps = 8;
  std::mt19937 rng(4);
  for (int v = 0; v < scene.height; v += 3)
    for (int u = 0; u < scene.width; u += 3) {
      const float z = scene.at(u, v);
      if (!(z > 0)) continue;
      const Eigen::Vector3f p = scene.point(u, v, z);
      int label = 0;
      for (size_t i = 0; i < objects.size(); ++i) {
        const Eigen::Vector3d c(objects[i]->info.center[0], objects[i]->info.center[1], objects[i]->info.center[2]);
        if ((p.cast<double>() - (truth[i].R * c + truth[i].t)).norm() < 0.4 * objects[i]->info.diameter) label = int(i) + 1;
      }
      if (label == 0 && rng() % 8) continue;  // fewer background points
      h.points.insert(h.points.end(), {p.x(), p.y(), p.z()});
      for (int k = 0; k < n_classes; ++k) h.seg_logits.push_back(k == label ? 5.f : 0.f);
      Eigen::Vector3d ctr = Eigen::Vector3d::Zero();
      std::vector<Eigen::Vector3d> kps(8, Eigen::Vector3d::Zero());
      if (label) {
        const Object& o = *objects[size_t(label - 1)];
        const Placed& at = votes[size_t(label - 1)];
        ctr = at.R * Eigen::Vector3d(o.info.center[0], o.info.center[1], o.info.center[2]) + at.t;
        for (int k = 0; k < 8; ++k)
          kps[size_t(k)] = at.R * Eigen::Vector3d(o.info.keypoints[size_t(k)][0], o.info.keypoints[size_t(k)][1],
                                                  o.info.keypoints[size_t(k)][2]) + at.t;
      }
      const Eigen::Vector3d pd = p.cast<double>();
      for (int a = 0; a < 3; ++a) h.ctr_ofs.push_back(float(pd[a] - ctr[a]));
      for (int k = 0; k < 8; ++k)
        for (int a = 0; a < 3; ++a) h.kp_ofs.push_back(float(pd[a] - kps[size_t(k)][a]));
    }
  h.n_points = int(h.points.size() / 3);
  return h;
}

double add_error(const Object& o, const Eigen::Matrix3d& R, const Eigen::Vector3d& t, const Placed& gt) {
  double sum = 0;
  for (const auto& v : o.mesh.vertices) sum += ((R * v + t) - (gt.R * v + gt.t)).norm();
  return sum / double(o.mesh.vertices.size());
}

struct MultiObjectFrame {
  Object ape = lmo_object(1, 1, "ape"), cat = lmo_object(6, 2, "cat"), duck = lmo_object(9, 3, "duck");
  Scene scene = camera_scene();
  Placed ape_at = scene.place(ape, -0.08, 0.0, 0.7), cat_at = scene.place(cat, 0.1, 0.05, 2.0);
  FramePlan plan;
  ModelConfig config;
  MultiObjectFrame() {
    const CameraIntrinsics cam = linemod_camera();
    const Plane floor = scene.floor();
    SensorNoise noise;
    noise.sigma = 1.0, noise.seed = 3;  // mm
    const std::vector<Mesh> mm = {scaled_mesh(ape.mesh, 1000), scaled_mesh(cat.mesh, 1000)};
    Plane floor_mm = floor;
    floor_mm.offset *= 1000;
    const DepthImage d = render_depth(cam, {{&mm[0], ape_at.R, ape_at.t * 1000}, {&mm[1], cat_at.R, cat_at.t * 1000}},
                                      &floor_mm, noise);
    plan.scene = metric_depth(d.data, d.width, d.height, 0.001, cam);
    SupportPlane sp;  // normal·X + offset = 0 with the normal toward the camera (offset > 0)
    sp.normal = floor.normal, sp.offset = -floor.offset;
    if (sp.offset < 0) sp.normal = -sp.normal, sp.offset = -sp.offset;
    plan.planes = {sp};
    plan.windows.resize(1);
    plan.windows[0].rect = {0, 0, cam.width, cam.height};
    config.dataset = "ycb";  // one pose per detected class
    config.n_classes = 4, config.n_kps = 8;
  }
  PoseSearch search(SearchSettings s = {}) const {
    return PoseSearch(config, {ape.info, cat.info, duck.info}, {ape.surface, cat.surface, duck.surface}, s);
  }
  mutable WorkerPool workers{3};  // more than the keypoints' and windows' waiters
};

TEST(PoseSearch, VerifiesEachObjectOfAMultiObjectModel) {
  const MultiObjectFrame f;
  // The network votes the ape's pose 90 degrees off in yaw and the cat's exactly.
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(kPi / 2, f.plan.planes[0].normal).toRotationMatrix();
  const Eigen::Vector3d ape_centre = f.ape_at.R * Eigen::Vector3d(f.ape.info.center[0], f.ape.info.center[1], f.ape.info.center[2]) + f.ape_at.t;
  const Placed ape_vote{turn * f.ape_at.R, ape_centre + turn * (f.ape_at.t - ape_centre)};
  const HeadOutputs heads = voting_heads(f.plan.scene, {&f.ape, &f.cat}, {f.ape_at, f.cat_at}, {ape_vote, f.cat_at}, 4);
  const std::vector<VerifiedPose> poses = f.search().finish(f.plan, {heads}, f.workers);
  ASSERT_EQ(poses.size(), 2u);  // the duck: no point labelled, not reported by a multi-object model
  for (const VerifiedPose& p : poses) {
    const Object& o = p.pose.name == "ape" ? f.ape : f.cat;
    const Placed& gt = p.pose.name == "ape" ? f.ape_at : f.cat_at;
    EXPECT_TRUE(p.pose.found) << p.pose.name << ": " << p.pose.reason;
    EXPECT_TRUE(p.verified);
    EXPECT_EQ(p.refinement, "icp");
    EXPECT_GE(p.pose.score, 0.85) << p.pose.name;
    EXPECT_LT(add_error(o, p.pose.R, p.pose.t, gt), 0.1 * o.info.diameter) << p.pose.name;
    EXPECT_GE(p.hypotheses, 2);
  }
  // The ape's network pose was a quarter turn off; only a hypothesis put it right.
  const VerifiedPose& ape = poses[0].pose.name == "ape" ? poses[0] : poses[1];
  EXPECT_GT(add_error(f.ape, ape.network.R, ape.network.t, f.ape_at), 0.1 * f.ape.info.diameter);
  // Without the hypotheses (the network's pose refined alone) the ape is not right.
  SearchSettings alone;
  alone.yaw_hypotheses = 1;
  for (const VerifiedPose& p : f.search(alone).finish(f.plan, {heads}, f.workers)) {
    if (p.pose.name == "ape") {
      EXPECT_TRUE(!p.pose.found || add_error(f.ape, p.pose.R, p.pose.t, f.ape_at) > 0.1 * f.ape.info.diameter);
    }
  }
}

TEST(PoseSearch, APoseWhereTheDepthShowsSomethingElseIsNotFound) {
  const MultiObjectFrame f;
  // The duck voted onto the cat's place: refined there, it does not explain the cat's depth.
  const HeadOutputs heads = voting_heads(f.plan.scene, {&f.ape, &f.cat}, {f.ape_at, f.cat_at}, {f.ape_at, f.cat_at}, 4);
  HeadOutputs relabelled = heads;
  for (int n = 0; n < heads.n_points; ++n) {
    float* logits = &relabelled.seg_logits[size_t(n) * 4];
    if (logits[2] > 1) std::swap(logits[2], logits[3]);  // cat points -> duck
  }
  const std::vector<VerifiedPose> poses = f.search().finish(f.plan, {relabelled}, f.workers);
  ASSERT_EQ(poses.size(), 2u);
  for (const VerifiedPose& p : poses) {
    if (p.pose.name == "ape") {
      EXPECT_TRUE(p.pose.found) << p.pose.reason;
    } else {
      EXPECT_EQ(p.pose.name, "duck");
      EXPECT_FALSE(p.pose.found);
      EXPECT_NE(p.pose.reason.find("verification"), std::string::npos) << p.pose.reason;
      EXPECT_TRUE(p.pose.R.isIdentity() && p.pose.t.isZero());
    }
  }
}

TEST(PoseSearch, WithoutSurfacesOrRefinementTheNetworkPoseIsKeptUnverified) {
  const MultiObjectFrame f;
  const HeadOutputs heads = voting_heads(f.plan.scene, {&f.ape, &f.cat}, {f.ape_at, f.cat_at}, {f.ape_at, f.cat_at}, 4);
  SearchSettings off;
  off.refine = false;
  for (const VerifiedPose& p : f.search(off).finish(f.plan, {heads}, f.workers)) {
    EXPECT_TRUE(p.pose.found);
    EXPECT_FALSE(p.verified);
    EXPECT_EQ(p.refinement, "none: refinement off");
  }
  const PoseSearch bare(f.config, {f.ape.info, f.cat.info, f.duck.info}, {{}, {}, {}}, {});
  EXPECT_FALSE(bare.has_surfaces());
  for (const VerifiedPose& p : bare.finish(f.plan, {heads}, f.workers))
    EXPECT_EQ(p.refinement, "none: the model has no surface for '" + p.pose.name + "'");
}

// Windows and keypoints shared out to workers give what the calling thread alone gives (a pool
// without threads: every item runs on the waiter).
TEST(PoseSearch, WorkersGiveTheSerialResult) {
  MultiObjectFrame f;
  const HeadOutputs heads = voting_heads(f.plan.scene, {&f.ape, &f.cat}, {f.ape_at, f.cat_at}, {f.ape_at, f.cat_at}, 4);
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(kPi / 3, f.plan.planes[0].normal).toRotationMatrix();
  const HeadOutputs turned = voting_heads(f.plan.scene, {&f.ape, &f.cat}, {f.ape_at, f.cat_at},
                                          {{turn * f.ape_at.R, f.ape_at.t}, {f.cat_at.R, f.cat_at.t + Eigen::Vector3d(0.3, 0, 0)}}, 4);
  f.plan.windows.resize(3, f.plan.windows[0]);
  const std::vector<HeadOutputs> windows = {turned, heads, turned};
  WorkerPool none(0);
  const std::vector<VerifiedPose> serial = f.search().finish(f.plan, windows, none);
  const std::vector<VerifiedPose> shared = f.search().finish(f.plan, windows, f.workers);
  ASSERT_EQ(serial.size(), shared.size());
  ASSERT_EQ(serial.size(), 2u);
  for (size_t i = 0; i < serial.size(); ++i) {
    EXPECT_EQ(serial[i].pose.name, shared[i].pose.name);
    EXPECT_EQ(serial[i].pose.found, shared[i].pose.found);
    EXPECT_EQ(serial[i].pose.reason, shared[i].pose.reason);
    EXPECT_EQ(serial[i].pose.R, shared[i].pose.R);
    EXPECT_EQ(serial[i].pose.t, shared[i].pose.t);
    EXPECT_EQ(serial[i].pose.keypoints, shared[i].pose.keypoints);
    EXPECT_EQ(serial[i].pose.score, shared[i].pose.score);
    EXPECT_EQ(serial[i].window, shared[i].window);
    EXPECT_EQ(serial[i].hypotheses, shared[i].hypotheses);
    EXPECT_EQ(serial[i].refined.R, shared[i].refined.R);
    EXPECT_GT(serial[i].hypotheses, 0);
  }
}

TEST(PoseHypotheses, YawTurnsKeepTheCentreAndStepEvenly) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(0.1, -0.2, 0.9), centre(0.12, -0.18, 0.95), axis = Eigen::Vector3d(0, -1, 0.3).normalized();
  const Eigen::Vector3d centre_obj = R.transpose() * (centre - t);  // the object point at `centre`
  const std::vector<PoseHypothesis> h = yaw_hypotheses(R, t, centre, axis, 12);
  ASSERT_EQ(h.size(), 12u);
  EXPECT_TRUE(h[0].R.isApprox(R) && h[0].t.isApprox(t));
  for (int k = 0; k < 12; ++k) {
    EXPECT_TRUE((h[size_t(k)].R * centre_obj + h[size_t(k)].t).isApprox(centre, 1e-12));
    const Eigen::AngleAxisd d(h[size_t(k)].R * R.transpose());
    const double expected = std::min(2 * kPi * k / 12, 2 * kPi - 2 * kPi * k / 12);
    EXPECT_NEAR(d.angle(), expected, 1e-9) << k;
    if (k % 6) {
      EXPECT_NEAR(std::abs(d.axis().dot(axis)), 1, 1e-9) << k;
    }
  }
  const std::vector<PoseHypothesis> up = upright_yaw_hypotheses(R, t, centre, Eigen::Vector3d::UnitZ(), axis, 4);
  for (const PoseHypothesis& p : up) {
    EXPECT_TRUE((p.R * Eigen::Vector3d::UnitZ()).isApprox(axis, 1e-12));
    EXPECT_TRUE((p.R * centre_obj + p.t).isApprox(centre, 1e-12));
  }
}

ModelConfig window_model() {
  ModelConfig c;
  c.name = "small", c.img_w = 160, c.img_h = 120;
  c.input_camera = InputCamera{572.4114, 573.57043, 325.2611, 242.04899, 640, 480, true};
  return c;
}

TEST(InputPlan, WindowModelsSearchFramesAtTheirFocalLength) {
  const ModelConfig c = window_model();
  CameraIntrinsics k{572.4114, 573.57043, 325.2611, 242.04899, 0, 0};
  const InputPlan same = plan_input(c, 640, 480, k, FrameFit::Auto);
  EXPECT_TRUE(same.search);
  EXPECT_FALSE(same.rescale);
  const InputPlan window = plan_input(c, 160, 120, k, FrameFit::Auto);  // the frame is one window
  EXPECT_FALSE(window.search);
  k.fx = k.fy = 900;  // a longer lens: the frame shrinks to the trained focal length
  const InputPlan longer = plan_input(c, 1280, 720, k, FrameFit::Auto);
  EXPECT_TRUE(longer.rescale && longer.search);
  EXPECT_EQ(longer.to_focal.out_width, int(std::lround(1280 * 572.4114 / 900)));
  EXPECT_EQ(longer.to_focal.out_height, int(std::lround(720 * 573.57043 / 900)));
  EXPECT_NEAR(map_intrinsics(longer.to_focal, k).fx, 572.4114, 0.5);
  k.fx = k.fy = 250;  // matching it would need more than a 2x upscale
  EXPECT_THROW(plan_input(c, 640, 480, k, FrameFit::Auto), Error);
  k.fx = k.fy = 900;
  EXPECT_THROW(plan_input(c, 200, 150, k, FrameFit::Auto), Error);  // smaller than a window at 572
}

TEST(InputPlan, WholeFrameModelsResizeAndRefuseAFarOffFocalLength) {
  ModelConfig c = window_model();
  c.img_w = 640, c.img_h = 480;
  c.input_camera->window = false;
  CameraIntrinsics k{525, 525, 319.5, 239.5, 0, 0};
  EXPECT_FALSE(plan_input(c, 640, 480, k, FrameFit::Auto).search);  // 525 / 572: within 1.25
  k.fx = k.fy = 1066.8;
  try {
    plan_input(c, 640, 480, k, FrameFit::Auto);
    ADD_FAILURE() << "a focal length 1.86x the trained one was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("1066.8"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("572.41"), std::string::npos) << e.what();
  }
  c.input_camera.reset();  // a file without its geometry: whole-frame, unchecked
  EXPECT_FALSE(plan_input(c, 640, 480, k, FrameFit::Auto).search);
  c = window_model();
  k.fx = k.fy = 572.4;
  const InputPlan crop = plan_input(c, 640, 480, k, FrameFit::Crop, 10, 20);
  EXPECT_FALSE(crop.search);
  EXPECT_EQ(crop.mapping.mode, MappingMode::Crop);
  EXPECT_EQ(crop.mapping.crop_x, 10);
}

}  // namespace
}  // namespace vkpose
