#include "src/pipeline/pose_hypotheses.h"

#include <cmath>

#include <Eigen/Geometry>

namespace vkpose {

std::vector<PoseHypothesis> yaw_hypotheses(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, const Eigen::Vector3d& centre,
                                           const Eigen::Vector3d& axis, int count) {
  std::vector<PoseHypothesis> out;
  for (int k = 0; k < std::max(1, count); ++k) {
    const Eigen::Matrix3d turn = Eigen::AngleAxisd(2 * M_PI * k / std::max(1, count), axis.normalized()).toRotationMatrix();
    out.push_back({turn * R, centre + turn * (t - centre)});
  }
  return out;
}

std::vector<PoseHypothesis> upright_yaw_hypotheses(const Eigen::Matrix3d& R, const Eigen::Vector3d& t,
                                                   const Eigen::Vector3d& centre, const Eigen::Vector3d& up_object,
                                                   const Eigen::Vector3d& axis, int count) {
  const Eigen::Matrix3d level =
      Eigen::Quaterniond::FromTwoVectors(R * up_object.normalized(), axis.normalized()).toRotationMatrix();
  return yaw_hypotheses(level * R, centre + level * (t - centre), centre, axis, count);
}

}  // namespace vkpose
