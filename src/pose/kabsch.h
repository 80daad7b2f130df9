// Least-squares rigid transform (Kabsch/Arun, unweighted, with the reflection fix) as the
// official best_fit_transform (swin_de_pose/utils/pvn3d_eval_utils_kpls.py): the [R|t] minimising Σ ||R a_i + t − b_i||².
#pragma once
#include <Eigen/Core>
#include <vector>

namespace vkpose {

struct RigidTransform {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
};

// a, b: the same number (≥ 3) of corresponding points; throws otherwise.
RigidTransform fit_rigid_transform(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b);

}  // namespace vkpose
