// The vectorised blurring mean shift against the plain double-precision reference, and its
// edge cases (no points, one point, identical points, the iteration cap, ties).
#include <gtest/gtest.h>

#include <random>

#include "src/pose/mean_shift.h"
#include "tests/reference_pose.h"

namespace vkpose {
namespace {

std::vector<Eigen::Vector3f> clusters(const std::vector<std::pair<Eigen::Vector3f, int>>& spec, float sigma, int seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> n(0, sigma);
  std::vector<Eigen::Vector3f> p;
  for (const auto& [c, count] : spec)
    for (int i = 0; i < count; ++i) p.push_back(c + Eigen::Vector3f(n(rng), n(rng), n(rng)));
  std::shuffle(p.begin(), p.end(), rng);
  return p;
}

// Sizes that are not multiples of the 8-lane vectors; a dominant cluster, a smaller one and
// scattered outliers, like centre votes.
TEST(MeanShift, MatchesPlainReference) {
  for (int M : {1, 7, 9, 203, 517}) {
    const int big = std::max(1, M * 6 / 10), small = M * 3 / 10, rest = M - big - small;
    auto pts = clusters({{{0.1f, -0.05f, 0.9f}, big}, {{0.2f, 0.0f, 1.0f}, small}}, 0.012f, M);
    std::mt19937 rng(M);
    std::uniform_real_distribution<float> u(-0.3f, 0.3f);
    for (int i = 0; i < rest; ++i) pts.emplace_back(u(rng), u(rng), 1.0f + u(rng));
    const MeanShiftResult got = mean_shift(pts);
    const test::ReferenceMeanShift want = test::reference_mean_shift(pts, 0.04, 300);
    EXPECT_LT((got.mode.cast<double>() - want.mode).norm(), 1e-5) << "M = " << M;
    EXPECT_NEAR(got.iterations, want.iterations, 1) << "M = " << M;
    int mismatches = 0;
    for (int i = 0; i < M; ++i) mismatches += bool(got.inliers[i]) != want.inliers[i];
    EXPECT_EQ(mismatches, 0) << "M = " << M;
    EXPECT_GE(got.inlier_count, big * 9 / 10) << "M = " << M;
  }
}

TEST(MeanShift, NoPointsAndOnePoint) {
  const MeanShiftResult none = mean_shift(std::vector<Eigen::Vector3f>{});
  EXPECT_EQ(none.mode_index, -1);
  EXPECT_TRUE(none.inliers.empty());
  const MeanShiftResult one = mean_shift(std::vector<Eigen::Vector3f>{{0.3f, -0.2f, 1.1f}});
  EXPECT_EQ(one.mode, Eigen::Vector3f(0.3f, -0.2f, 1.1f));
  EXPECT_EQ(one.inlier_count, 1);
  EXPECT_EQ(one.iterations, 1);
}

TEST(MeanShift, IdenticalPointsStayPut) {
  const std::vector<Eigen::Vector3f> pts(37, Eigen::Vector3f(0.01f, 0.02f, 0.5f));
  const MeanShiftResult r = mean_shift(pts);
  EXPECT_EQ(r.mode, pts[0]);
  EXPECT_EQ(r.inlier_count, 37);
  EXPECT_EQ(r.mode_index, 0);  // every count ties: the first point, like torch.max
}

TEST(MeanShift, StopsAfterMaxIterPlusOne) {
  // A long chain 0.03 m apart collapses slowly: the cap decides.
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 40; ++i) pts.emplace_back(0.03f * i, 0.f, 1.f);
  EXPECT_EQ(mean_shift(pts, {0.04f, 0}).iterations, 1);
  EXPECT_EQ(mean_shift(pts, {0.04f, 2}).iterations, 3);
  const MeanShiftResult full = mean_shift(pts);
  EXPECT_LE(full.iterations, 301);
  EXPECT_GT(full.iterations, 3);
}

TEST(MeanShift, FarApartClustersDoNotInteract) {
  // 2 m apart: the weights underflow to exactly 0 and each cluster converges on its own; the
  // larger one wins and its points are exactly the inliers.
  auto pts = clusters({{{0.f, 0.f, 1.f}, 30}, {{2.f, 0.f, 1.f}, 20}}, 0.005f, 5);
  const MeanShiftResult r = mean_shift(pts);
  EXPECT_LT(r.mode.x(), 0.1f);
  EXPECT_EQ(r.inlier_count, 30);
  for (size_t i = 0; i < pts.size(); ++i) EXPECT_EQ(bool(r.inliers[i]), pts[i].x() < 1.f);
}

}  // namespace
}  // namespace vkpose
