// Pose refinement: robust point-to-plane ICP of measured depth points (camera frame) against an
// object's surface model, from a rough pose (p_camera = R p_object + t, metres).
#pragma once
#include <Eigen/Core>
#include <vector>

#include "src/refine/surface_index.h"
#include "src/scene/surface_model.h"

namespace vkpose {

struct IcpOptions {
  int max_iterations = 30;
  double keep_fraction = 0.8;    // trimmed: only the best-matching share of correspondences each iteration
  double max_distance_m = 0.02;  // correspondences farther than this are ignored
  double huber_m = 0.005;
  double inlier_m = 0.005;  // for inlier_fraction
  double min_step_m = 1e-5, min_step_rad = 1e-5;  // convergence
  // Pair measured points only with surface points that face the camera at the current pose: the
  // depth sees only the front of an object, and a pose floating in front of the measured surface
  // would otherwise fit it with the object's back.
  bool front_facing_only = false;
};

struct IcpResult {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  double residual_m = 0;       // RMS point-to-plane residual of the kept correspondences at the returned pose (0: none)
  double inlier_fraction = 0;  // share of scene points within inlier_m of their nearest surface point there
  int iterations = 0;          // pose updates made (0 when the start pose is returned)
  bool converged = false;      // the last update was below both min_step thresholds
};

// Each iteration pairs the scene points, moved into the object frame, with their nearest surface
// points, keeps the closest keep_fraction of the pairs within max_distance_m, and takes one
// Huber-weighted Gauss-Newton step on the point-to-plane residuals n · (q - m), applied to R by the
// exponential map. `index` is built over `model.points`. Fewer than 6 kept correspondences or a degenerate system
// (a direction the correspondences do not constrain) at any iteration returns the start pose
// (R0, t0), converged = false, with the residual and inlier share evaluated there. Throws an Error
// when the model's points, normals and the index differ in size.
IcpResult refine_pose(const SurfaceModel& model, const SurfaceIndex& index,
                      const std::vector<Eigen::Vector3f>& scene_points, const Eigen::Matrix3d& R0,
                      const Eigen::Vector3d& t0, const IcpOptions& o);

}  // namespace vkpose
