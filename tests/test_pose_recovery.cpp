// Pose recovery (src/pose): parity with the reference post-processing on the golden head
// outputs, the ground-truth-offset end-to-end check, the YCB multi-object path, and Kabsch.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>
#include <random>

#include "core/error.h"
#include "models/format/model_weights.h"
#include "src/pose/kabsch.h"
#include "src/pose/pose_recovery.h"
#include "models/format/tensor_file.h"
#include "tests/test_data.h"

namespace vkpose {
namespace {

double rotation_error_deg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const double d = (a - b).norm();  // ||A−B||_F = 2√2 sin(θ/2), robust at tiny angles
  return 2 * std::asin(std::min(1.0, d / (2 * std::sqrt(2.0)))) * 180 / M_PI;
}

HeadOutputs golden_heads(const TensorFile& g, const ModelConfig& c) {
  const int N = int(g.get("pre.cld_xyz0").shape[1]);
  return HeadOutputs::from_torch_layout(g.get("pre.cld_xyz0").to_f32(), g.get("net.head.pred_rgbd_segs").to_f32(),
                                        g.get("net.head.pred_ctr_ofs").to_f32(), g.get("net.head.pred_kp_ofs").to_f32(),
                                        N, c.n_classes, c.n_kps);
}

// Tolerances: the reference runs the same float32 algorithm in torch with another summation
// order, so converged modes agree to ~1e-6 m; labels must agree exactly.
void expect_parity(const std::string& dir) {
  const ModelWeights w = ModelWeights::load(dir + "/model.vkpw");
  const auto g = TensorFile::open(dir + "/golden.safetensors");
  const HeadOutputs h = golden_heads(*g, w.config());
  EXPECT_EQ(segment_labels(h), g->get("post.mask").to_i32());
  const auto poses = recover_poses(h, w.objects(), recovery_options(w.config()));
  const auto class_ids = g->get("post.class_ids").to_i32();
  const auto kp3d = g->get("post.kp3d").to_f32();
  const auto ref = g->get("post.poses").to_f32();
  ASSERT_EQ(poses.size(), class_ids.size());
  const int K = w.config().n_kps + 1;
  for (size_t o = 0; o < poses.size(); ++o) {
    EXPECT_EQ(poses[o].class_index, class_ids[o]);
    EXPECT_TRUE(poses[o].found);
    double kp_err = 0;
    for (int k = 0; k < K; ++k)
      for (int d = 0; d < 3; ++d) kp_err = std::max(kp_err, double(std::abs(poses[o].keypoints[k][d] - kp3d[(o * K + k) * 3 + d])));
    EXPECT_LT(kp_err, 2e-6) << "voted keypoints, object " << o;
    Eigen::Matrix3d R;
    Eigen::Vector3d t;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) R(r, c) = ref[o * 12 + r * 4 + c];
      t(r) = ref[o * 12 + r * 4 + 3];
    }
    EXPECT_LT(rotation_error_deg(poses[o].R, R), 2e-3) << "object " << o;
    EXPECT_LT((poses[o].t - t).norm(), 2e-6) << "object " << o;
  }
}

TEST(PoseRecovery, MatchesReferenceOnTinyGolden) { expect_parity(test_data_dir() + "/tiny"); }
TEST(PoseRecovery, MatchesReferenceOnLineModGolden) { expect_parity(golden_lm_dir()); }

// The keypoints' mean shifts shared out to workers give, bit for bit, those run one after another.
TEST(PoseRecovery, WorkersGiveTheSerialPoses) {
  const std::string dir = test_data_dir() + "/tiny";
  const ModelWeights w = ModelWeights::load(dir + "/model.vkpw");
  const HeadOutputs h = golden_heads(*TensorFile::open(dir + "/golden.safetensors"), w.config());
  ASSERT_GT(h.n_kps, 3);  // more keypoints than the pool has threads
  const PoseOptions serial = recovery_options(w.config());
  WorkerPool workers(3);
  PoseOptions shared = serial;
  shared.workers = &workers;
  const std::vector<ObjectPose> a = recover_poses(h, w.objects(), serial), b = recover_poses(h, w.objects(), shared);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_FALSE(a.empty());
  for (size_t o = 0; o < a.size(); ++o) {
    EXPECT_TRUE(a[o].found);
    EXPECT_EQ(a[o].found, b[o].found);
    EXPECT_EQ(a[o].keypoints, b[o].keypoints) << "object " << o;
    EXPECT_EQ(a[o].R, b[o].R) << "object " << o;
    EXPECT_EQ(a[o].t, b[o].t) << "object " << o;
    EXPECT_EQ(a[o].n_inliers, b[o].n_inliers);
  }
}

// Heads replaced by the exact offsets of the rendered ground truth (point − keypoint): the
// recovered pose must be the ground truth within 0.5 mm and 0.05°.
TEST(PoseRecovery, GroundTruthOffsetsGiveGroundTruthPose) {
  const std::string dir = test_data_dir() + "/tiny";
  const ModelWeights w = ModelWeights::load(dir + "/model.vkpw");
  const auto g = TensorFile::open(dir + "/golden.safetensors");
  const ObjectInfo& obj = w.objects().at(0);
  const auto cls = g->get("gt.point_cls").to_i32();
  const auto gt_ids = g->get("gt.class_ids").to_i32();
  const auto gt_poses = g->get("gt.poses").to_f32();
  const size_t at = std::find(gt_ids.begin(), gt_ids.end(), obj.class_index) - gt_ids.begin();
  ASSERT_LT(at, gt_ids.size());
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R(r, c) = gt_poses[at * 12 + r * 4 + c];
    t(r) = gt_poses[at * 12 + r * 4 + 3];
  }
  // The LM-O ground-truth rotations are not exactly orthonormal (|R R^T - I| ~ 2e-3): use the
  // nearest rotation as the ground truth.
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  R = svd.matrixU() * svd.matrixV().transpose();
  HeadOutputs h;
  h.n_points = int(cls.size()), h.n_classes = w.config().n_classes, h.n_kps = w.config().n_kps;
  h.points = g->get("pre.cld_xyz0").to_f32();
  h.seg_logits.assign(size_t(h.n_points) * h.n_classes, 0.f);
  h.ctr_ofs.resize(size_t(h.n_points) * 3);
  h.kp_ofs.resize(size_t(h.n_points) * h.n_kps * 3);
  auto cam = [&](const std::array<double, 3>& p) -> Eigen::Vector3d { return R * Eigen::Vector3d(p[0], p[1], p[2]) + t; };
  int members = 0;
  for (int n = 0; n < h.n_points; ++n) {
    const bool mine = cls[n] == obj.class_index;
    members += mine;
    h.seg_logits[size_t(n) * h.n_classes + (mine ? obj.class_index : 0)] = 1.f;
    const Eigen::Vector3d p(h.points[3 * n], h.points[3 * n + 1], h.points[3 * n + 2]);
    const Eigen::Vector3d c = p - cam(obj.center);
    for (int d = 0; d < 3; ++d) h.ctr_ofs[3 * n + d] = float(c[d]);
    for (int k = 0; k < h.n_kps; ++k) {
      const Eigen::Vector3d o = p - cam(obj.keypoints[k]);
      for (int d = 0; d < 3; ++d) h.kp_ofs[(size_t(n) * h.n_kps + k) * 3 + d] = float(o[d]);
    }
  }
  ASSERT_GT(members, 20);
  const auto poses = recover_poses(h, w.objects(), recovery_options(w.config()));
  ASSERT_EQ(poses.size(), 1u);
  EXPECT_TRUE(poses[0].found);
  EXPECT_EQ(poses[0].n_points, members);
  EXPECT_EQ(poses[0].n_inliers, members);
  EXPECT_LT(rotation_error_deg(poses[0].R, R), 0.05);
  EXPECT_LT((poses[0].t - t).norm(), 0.5e-3);
}

ObjectInfo box_object(int cls, double size, double radius) {
  ObjectInfo o;
  o.name = "box" + std::to_string(cls);
  o.id = cls, o.class_index = cls, o.radius = radius;
  for (int k = 0; k < 8; ++k) o.keypoints.push_back({(k & 1 ? size : -size), (k & 2 ? size : -size) * 0.7, (k & 4 ? size : -size) * 0.4});
  o.center = {0.001, -0.002, 0.003};
  return o;
}

TEST(PoseRecovery, EmptyObjectGetsIdentityAndFlag) {
  HeadOutputs h;
  h.n_points = 5, h.n_classes = 2, h.n_kps = 8;
  h.points.assign(15, 0.5f);
  h.seg_logits.assign(10, 0.f);  // ties -> class 0 everywhere
  h.ctr_ofs.assign(15, 0.f);
  h.kp_ofs.assign(5 * 24, 0.f);
  const auto poses = recover_poses(h, {box_object(1, 0.05, 0)});
  ASSERT_EQ(poses.size(), 1u);
  EXPECT_FALSE(poses[0].found);
  EXPECT_EQ(poses[0].n_points, 0);
  EXPECT_TRUE(poses[0].R.isIdentity());
  EXPECT_TRUE(poses[0].t.isZero());
}

TEST(PoseRecovery, BadInputIsReportedByName) {
  HeadOutputs h;
  h.n_points = 4, h.n_classes = 2, h.n_kps = 8;
  h.points.assign(12, 0.f);
  h.seg_logits.assign(8, 0.f);
  h.ctr_ofs.assign(12, 0.f);
  h.kp_ofs.assign(10, 0.f);
  try {
    recover_poses(h, {});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("kp_ofs"), std::string::npos) << e.what();
  }
  h.kp_ofs.assign(4 * 24, 0.f);
  h.points[4] = NAN;
  EXPECT_THROW(recover_poses(h, {}), Error);
  h.points[4] = 0;
  ObjectInfo bad = box_object(1, 0.05, 0);
  bad.keypoints.pop_back();
  EXPECT_THROW(recover_poses(h, {bad}), Error);
}

// Two objects with exact offsets plus stray points labelled with the wrong class whose centre
// votes lie in the other object's cluster: the centre-cluster refinement relabels them.
TEST(PoseRecovery, MultiObjectPathRefinesMaskAndFitsEveryClass) {
  const std::vector<ObjectInfo> objects = {box_object(1, 0.04, 0.06), box_object(3, 0.03, 0.05)};
  const Eigen::Matrix3d R1 = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Matrix3d R3 = Eigen::AngleAxisd(-1.1, Eigen::Vector3d(0, 1, 0.5).normalized()).toRotationMatrix();
  const Eigen::Vector3d t1(0.1, 0.0, 0.8), t3(-0.15, 0.05, 0.9);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-0.03f, 0.03f);
  HeadOutputs h;
  h.n_classes = 4, h.n_kps = 8;
  std::vector<int> truth;
  auto add_point = [&](int label, int true_cls, const Eigen::Matrix3d& R, const Eigen::Vector3d& t, const ObjectInfo& o) {
    const Eigen::Vector3d p = t + Eigen::Vector3d(u(rng), u(rng), u(rng));
    for (int d = 0; d < 3; ++d) h.points.push_back(float(p[d]));
    for (int c = 0; c < h.n_classes; ++c) h.seg_logits.push_back(c == label ? 2.f : 0.f);
    const Eigen::Vector3d c = p - (R * Eigen::Vector3d(o.center[0], o.center[1], o.center[2]) + t);
    for (int d = 0; d < 3; ++d) h.ctr_ofs.push_back(float(c[d]));
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3d kp = p - (R * Eigen::Vector3d(o.keypoints[k][0], o.keypoints[k][1], o.keypoints[k][2]) + t);
      for (int d = 0; d < 3; ++d) h.kp_ofs.push_back(float(kp[d]));
    }
    truth.push_back(true_cls);
  };
  for (int i = 0; i < 120; ++i) add_point(1, 1, R1, t1, objects[0]);
  for (int i = 0; i < 90; ++i) add_point(3, 3, R3, t3, objects[1]);
  for (int i = 0; i < 6; ++i) add_point(1, 3, R3, t3, objects[1]);  // mislabelled points of object 3
  for (int i = 0; i < 30; ++i) add_point(0, 0, R1, t1 + Eigen::Vector3d(0.5, 0, 0), objects[0]);
  h.n_points = int(truth.size());
  PoseOptions o;
  o.multi_object = true;
  EXPECT_EQ(refine_labels_by_centre_clusters(h, segment_labels(h), objects, o), truth);
  const auto poses = recover_poses(h, objects, o);
  ASSERT_EQ(poses.size(), 2u);
  EXPECT_EQ(poses[0].class_index, 1);
  EXPECT_EQ(poses[1].class_index, 3);
  EXPECT_EQ(poses[0].n_points, 120);
  EXPECT_EQ(poses[1].n_points, 96);
  EXPECT_LT(rotation_error_deg(poses[0].R, R1), 0.01);
  EXPECT_LT(rotation_error_deg(poses[1].R, R3), 0.01);
  EXPECT_LT((poses[0].t - t1).norm(), 1e-5);
  EXPECT_LT((poses[1].t - t3).norm(), 1e-5);
  // Without a radius the official code falls back to the raw mask.
  auto no_radius = objects;
  no_radius[1].radius = 0;
  EXPECT_EQ(refine_labels_by_centre_clusters(h, segment_labels(h), no_radius, o), segment_labels(h));
}

TEST(Kabsch, RecoversRotationAndFixesReflections) {
  std::mt19937 rng(1);
  std::normal_distribution<double> n(0, 0.05);
  std::vector<Eigen::Vector3d> a(9), b(9), mirrored(9);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(2.5, Eigen::Vector3d(-1, 0.3, 2).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(0.2, -0.1, 1.3);
  for (int i = 0; i < 9; ++i) {
    a[i] = {n(rng), n(rng), n(rng)};
    b[i] = R * a[i] + t;
    mirrored[i] = {-b[i].x(), b[i].y(), b[i].z()};
  }
  const RigidTransform T = fit_rigid_transform(a, b);
  EXPECT_LT((T.R - R).norm(), 1e-12);
  EXPECT_LT((T.t - t).norm(), 1e-12);
  const RigidTransform M = fit_rigid_transform(a, mirrored);  // best proper rotation, never a reflection
  EXPECT_NEAR(M.R.determinant(), 1.0, 1e-12);
  EXPECT_THROW(fit_rigid_transform({a[0], a[1]}, {b[0], b[1]}), Error);
}

}  // namespace
}  // namespace vkpose
