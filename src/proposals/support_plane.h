// The supporting plane (table, floor, wall) of a depth frame's points: RANSAC for the plane that
// holds the most points, then least-squares refits on its inliers.
#pragma once
#include <cmath>
#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

namespace vkpose {

// Points X with normal·X + offset = 0 (camera frame, metres). The normal points toward the
// camera (offset > 0), so distance() > 0 on the camera side.
struct SupportPlane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double offset = 0;
  int inliers = 0;
  // Standard deviation of the inliers along the shorter of the two in-plane axes: how wide the
  // plane is (a uniformly covered strip of width w gives w / sqrt(12)).
  double minor_spread_m = 0;
  double distance(const Eigen::Vector3d& p) const { return normal.dot(p) + offset; }
};

struct PlaneFitOptions {
  int iterations = 200;     // RANSAC hypotheses
  double inlier_m = 0.006;  // half-width of the inlier band at depths up to noise_reference_depth_m
  // Beyond this depth the band grows as (z / noise_reference_depth_m)², as depth-sensor noise does.
  double noise_reference_depth_m = 1.0;
  double min_inlier_share = 0.2;  // of the points given, else no plane
  int scoring_sample = 2048;      // hypotheses are counted on this many random points; refits use all
  uint32_t seed = 0;
};

// Half-width of the inlier band for a point at camera depth z (metres).
double inlier_band(const PlaneFitOptions& o, double z);
inline bool is_plane_inlier(const SupportPlane& plane, const Eigen::Vector3f& p, const PlaneFitOptions& o) {
  return std::abs(plane.distance(p.cast<double>())) <= inlier_band(o, p.z());
}

// RANSAC over point triples, scored on a random sample, then two least-squares refits on all the
// inliers. No plane when fewer than 3 points or fewer than min_inlier_share of them fit.
// Deterministic for a seed.
std::optional<SupportPlane> fit_support_plane(const std::vector<Eigen::Vector3f>& points, const PlaneFitOptions& o);

}  // namespace vkpose
