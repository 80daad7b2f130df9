#include "src/proposals/support_plane.h"

#include <random>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

namespace vkpose {
namespace {

// A uniform index below n from one 32-bit draw (the same on every standard library, unlike
// std::uniform_int_distribution).
size_t draw_index(std::mt19937& rng, size_t n) { return size_t((uint64_t(rng()) * n) >> 32); }

size_t count_inliers(const SupportPlane& plane, const std::vector<Eigen::Vector3f>& points, const PlaneFitOptions& o,
                     std::vector<size_t>* inliers) {
  size_t count = 0;
  if (inliers) inliers->clear();
  for (size_t i = 0; i < points.size(); ++i)
    if (is_plane_inlier(plane, points[i], o)) {
      ++count;
      if (inliers) inliers->push_back(i);
    }
  return count;
}

// The least-squares plane of the chosen points: through their mean, normal along the covariance's
// smallest eigenvector, oriented toward the camera.
SupportPlane least_squares_plane(const std::vector<Eigen::Vector3f>& points, const std::vector<size_t>& chosen) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (size_t i : chosen) mean += points[i].cast<double>();
  mean /= double(chosen.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (size_t i : chosen) {
    const Eigen::Vector3d d = points[i].cast<double>() - mean;
    cov += d * d.transpose();
  }
  cov /= double(chosen.size());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);  // eigenvalues ascending
  SupportPlane plane;
  plane.normal = eig.eigenvectors().col(0).normalized();
  plane.offset = -plane.normal.dot(mean);
  if (plane.offset < 0) plane.normal = -plane.normal, plane.offset = -plane.offset;
  plane.minor_spread_m = std::sqrt(std::max(0.0, eig.eigenvalues()(1)));
  return plane;
}

}  // namespace

double inlier_band(const PlaneFitOptions& o, double z) {
  const double r = z / o.noise_reference_depth_m;
  return o.inlier_m * std::max(1.0, r * r);
}

std::optional<SupportPlane> fit_support_plane(const std::vector<Eigen::Vector3f>& points, const PlaneFitOptions& o) {
  const size_t n = points.size();
  if (n < 3) return std::nullopt;
  std::mt19937 rng(o.seed);
  std::vector<Eigen::Vector3f> sample;
  if (n <= size_t(std::max(o.scoring_sample, 3))) {
    sample = points;
  } else {
    sample.reserve(size_t(o.scoring_sample));
    for (int i = 0; i < o.scoring_sample; ++i) sample.push_back(points[draw_index(rng, n)]);
  }

  std::optional<SupportPlane> best;
  size_t best_count = 0;
  for (int it = 0; it < o.iterations; ++it) {
    const Eigen::Vector3d a = points[draw_index(rng, n)].cast<double>();
    const Eigen::Vector3d b = points[draw_index(rng, n)].cast<double>();
    const Eigen::Vector3d c = points[draw_index(rng, n)].cast<double>();
    const Eigen::Vector3d normal = (b - a).cross(c - a);
    if (normal.norm() < 1e-12) continue;  // repeated or collinear points (a 1 mm² triangle gives 2e-6)
    SupportPlane h;
    h.normal = normal.normalized();
    h.offset = -h.normal.dot(a);
    const size_t count = count_inliers(h, sample, o, nullptr);
    if (count > best_count) best = h, best_count = count;
  }
  if (!best) return std::nullopt;

  std::vector<size_t> inliers;
  SupportPlane plane = *best;
  for (int refit = 0; refit < 2; ++refit) {
    if (count_inliers(plane, points, o, &inliers) < 3) return std::nullopt;
    plane = least_squares_plane(points, inliers);
  }
  plane.inliers = int(count_inliers(plane, points, o, nullptr));
  if (plane.inliers < 3 || double(plane.inliers) < o.min_inlier_share * double(n)) return std::nullopt;
  return plane;
}

}  // namespace vkpose
