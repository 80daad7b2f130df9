// NaN and infinity never reach a found pose, and MeanShift refuses bandwidths it cannot end on.
#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "src/pose/mean_shift.h"
#include "src/pose/pose_recovery.h"

namespace vkpose {
namespace {

// 64 points of class 1 near (0, 0, 1) m whose votes all point at them (zero offsets).
HeadOutputs heads() {
  HeadOutputs h;
  h.n_points = 64, h.n_classes = 2, h.n_kps = 8;
  for (int i = 0; i < h.n_points; ++i) {
    h.points.insert(h.points.end(), {0.001f * (i % 8), 0.001f * (i / 8), 1.f});
    h.seg_logits.insert(h.seg_logits.end(), {0.f, 1.f});
  }
  h.ctr_ofs.assign(size_t(h.n_points) * 3, 0.f);
  h.kp_ofs.assign(size_t(h.n_points) * h.n_kps * 3, 0.f);
  return h;
}

ObjectInfo object() {
  ObjectInfo o;
  o.name = "ape", o.id = 1, o.class_index = 1, o.diameter = 0.1;
  for (int k = 0; k < 8; ++k) o.keypoints.push_back({0.01 * (k & 1), 0.01 * ((k >> 1) & 1), 0.01 * (k >> 2)});
  return o;
}

TEST(PoseGuards, FinitePoseIsFound) {
  const auto poses = recover_poses(heads(), {object()});
  ASSERT_EQ(poses.size(), 1u);
  EXPECT_TRUE(poses[0].found);
  EXPECT_TRUE(poses[0].R.allFinite() && poses[0].t.allFinite());
}

TEST(PoseGuards, NonFiniteFitIsNotFound) {
  ObjectInfo o = object();
  o.keypoints[2][0] = std::nan("");
  const auto poses = recover_poses(heads(), {o});
  ASSERT_EQ(poses.size(), 1u);
  EXPECT_FALSE(poses[0].found);
  EXPECT_EQ(poses[0].reason, "the voted keypoints or the fitted pose are not finite");
  EXPECT_TRUE(poses[0].R.isIdentity() && poses[0].t.isZero());
  EXPECT_EQ(poses[0].score, 0);
}

TEST(PoseGuards, UnlabelledObjectSaysWhy) {
  HeadOutputs h = heads();
  for (int i = 0; i < h.n_points; ++i) h.seg_logits[2 * i] = 2.f;  // all background
  const auto poses = recover_poses(h, {object()});
  ASSERT_EQ(poses.size(), 1u);
  EXPECT_FALSE(poses[0].found);
  EXPECT_EQ(poses[0].reason, "no point was labelled with this class");
}

TEST(PoseGuards, MeanShiftRefusesBandwidthsWithoutAnEnd) {
  const std::vector<Eigen::Vector3f> pts = {{0, 0, 1}, {0.01f, 0, 1}};
  for (float bw : {0.f, -0.04f, INFINITY, NAN, 1e30f}) EXPECT_THROW(mean_shift(pts, {bw, 300}), Error) << bw;
  EXPECT_NO_THROW(mean_shift(pts, {0.04f, 300}));
}

}  // namespace
}  // namespace vkpose
