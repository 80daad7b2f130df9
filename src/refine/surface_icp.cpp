#include "src/refine/surface_icp.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace vkpose {
namespace {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

constexpr int kMinCorrespondences = 6;
// The scaled system is degenerate when its smallest LDLT pivot is below this share of the largest:
// some motion (e.g. sliding along a plane) leaves the residuals unchanged.
constexpr double kMinPivotRatio = 1e-6;

struct Correspondence {
  double squared_distance;  // scene point to its nearest surface point
  double residual;          // n · (q - m), object frame
  Eigen::Vector3d q_cross_n, n;  // the residual's Jacobian: rotation, translation
};

struct Matches {
  std::vector<Correspondence> kept;  // the best keep_fraction of those within max_distance_m
  int inliers = 0;                   // scene points within inlier_m
};

// Pairs each finite scene point, moved into the object frame by the pose's inverse, with its
// nearest surface point, then keeps the closest keep_fraction of those within max_distance_m.
// `hints` carries each scene point's previous nearest surface point to speed the search up.
void match(const SurfaceModel& model, const SurfaceIndex& index, const std::vector<Eigen::Vector3f>& scene,
           const Eigen::Matrix3d& R, const Eigen::Vector3d& t, const IcpOptions& o, std::vector<int>& hints,
           Matches& out) {
  const double max_d2 = o.max_distance_m * o.max_distance_m, inlier_d2 = o.inlier_m * o.inlier_m;
  const Eigen::Matrix3d Rt = R.transpose();
  const Eigen::Vector3d camera = -(Rt * t);  // the camera's centre in the object frame
  out.kept.clear();
  out.inliers = 0;
  for (size_t i = 0; i < scene.size(); ++i) {
    if (!scene[i].allFinite()) continue;
    const Eigen::Vector3d q = Rt * (scene[i].cast<double>() - t);
    const SurfaceNearest near = index.nearest(q.cast<float>(), std::max(max_d2, inlier_d2), hints[i]);
    if (near.index < 0) continue;
    hints[i] = near.index;
    const Eigen::Vector3d m = model.points[size_t(near.index)].cast<double>();
    const Eigen::Vector3d n = model.normals[size_t(near.index)].cast<double>();
    if (o.front_facing_only && n.dot(camera - m) <= 0) continue;
    out.inliers += near.squared_distance <= inlier_d2;
    if (near.squared_distance > max_d2) continue;
    out.kept.push_back({near.squared_distance, n.dot(q - m), q.cross(n), n});
  }
  const size_t keep = size_t(std::ceil(o.keep_fraction * double(out.kept.size())));
  if (keep < out.kept.size()) {
    std::nth_element(out.kept.begin(), out.kept.begin() + long(keep), out.kept.end(),
                     [](const Correspondence& a, const Correspondence& b) {
                       return a.squared_distance < b.squared_distance;
                     });
    out.kept.resize(keep);
  }
}

// One Gauss-Newton step (rotation vector, translation) of the Huber-weighted point-to-plane
// residuals, linearised as r + (q x n)·delta + n·tau. False when the system is degenerate.
bool solve_step(const std::vector<Correspondence>& kept, double huber_m, Eigen::Vector3d& delta,
                Eigen::Vector3d& tau) {
  Matrix6d A = Matrix6d::Zero();
  Vector6d b = Vector6d::Zero();
  double lever2 = 0;
  for (const Correspondence& c : kept) {
    const double a = std::abs(c.residual);
    const double w = a <= huber_m ? 1.0 : huber_m / a;
    Vector6d J;
    J << c.q_cross_n, c.n;
    A.noalias() += w * J * J.transpose();
    b.noalias() += (w * c.residual) * J;
    lever2 += c.q_cross_n.squaredNorm();
  }
  // Rotation columns scaled by their RMS size (metres) so that the pivot ratio compares like with like.
  const double lever = std::sqrt(lever2 / double(kept.size()));
  if (!(lever > 0)) return false;
  Vector6d scale;
  scale << Eigen::Vector3d::Constant(1.0 / lever), Eigen::Vector3d::Ones();
  const Eigen::LDLT<Matrix6d> ldlt(scale.asDiagonal() * A * scale.asDiagonal());
  if (ldlt.info() != Eigen::Success) return false;
  const Vector6d pivots = ldlt.vectorD().cwiseAbs();
  if (!(pivots.minCoeff() > kMinPivotRatio * pivots.maxCoeff())) return false;
  const Vector6d x = scale.asDiagonal() * ldlt.solve(-(scale.asDiagonal() * b));
  if (!x.allFinite()) return false;
  delta = x.head<3>();
  tau = x.tail<3>();
  return true;
}

Eigen::Matrix3d exp_so3(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  if (angle == 0) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

}  // namespace

IcpResult refine_pose(const SurfaceModel& model, const SurfaceIndex& index,
                      const std::vector<Eigen::Vector3f>& scene_points, const Eigen::Matrix3d& R0,
                      const Eigen::Vector3d& t0, const IcpOptions& o) {
  if (model.normals.size() != model.points.size() || index.size() != model.points.size())
    throw Error("refine_pose: the surface model's points, normals and index differ in size");
  IcpResult result;
  result.R = R0, result.t = t0;
  std::vector<int> hints(scene_points.size(), -1);
  Matches matches;
  bool failed = false;
  for (int it = 0; it < o.max_iterations; ++it) {
    match(model, index, scene_points, result.R, result.t, o, hints, matches);
    Eigen::Vector3d delta, tau;
    if (matches.kept.size() < kMinCorrespondences || !solve_step(matches.kept, o.huber_m, delta, tau)) {
      failed = true;
      break;
    }
    // The step moves the object-frame scene points, q' = exp(delta) q + tau; as a pose update that is
    // R' = R exp(delta)^T, t' = t - R' tau (so |t' - t| = |tau|).
    const Eigen::Matrix3d R = result.R * exp_so3(delta).transpose();
    result.R = Eigen::Quaterniond(R).normalized().toRotationMatrix();
    result.t -= result.R * tau;
    ++result.iterations;
    if (tau.norm() < o.min_step_m && delta.norm() < o.min_step_rad) {
      result.converged = true;
      break;
    }
  }
  if (failed) {
    result.R = R0, result.t = t0;
    result.iterations = 0;
    result.converged = false;
  }
  match(model, index, scene_points, result.R, result.t, o, hints, matches);
  double sum2 = 0;
  for (const Correspondence& c : matches.kept) sum2 += c.residual * c.residual;
  result.residual_m = matches.kept.empty() ? 0.0 : std::sqrt(sum2 / double(matches.kept.size()));
  result.inlier_fraction = scene_points.empty() ? 0.0 : double(matches.inliers) / double(scene_points.size());
  return result;
}

}  // namespace vkpose
