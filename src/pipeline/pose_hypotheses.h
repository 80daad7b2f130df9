// Alternative poses aimed at the network's measured failure mode: on rendered scenes its
// rotation is most often wrong about the object's up axis (a wrong yaw of an object standing on
// a surface), so each network pose is also tried turned about that axis through the object's
// centre, each then refined and the best kept by its fit and verification.
#pragma once
#include <vector>

#include <Eigen/Core>

namespace vkpose {

struct PoseHypothesis {
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
};

// `count` poses (the given one first): R_k = Rot(axis, 2 pi k / count) R, turned about the
// camera-frame point `centre` (which stays where it is). `axis`: a unit vector, camera frame.
std::vector<PoseHypothesis> yaw_hypotheses(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, const Eigen::Vector3d& centre,
                                           const Eigen::Vector3d& axis, int count);

// The same turns of the pose first set upright: the smallest rotation that takes the object's
// up axis (`up_object`, object frame, unit) onto `axis` (camera frame, unit), applied about
// `centre`. For an object standing on a surface whose normal is `axis`, these poses keep the
// network's heading but not its tilt, the other error it makes.
std::vector<PoseHypothesis> upright_yaw_hypotheses(const Eigen::Matrix3d& R, const Eigen::Vector3d& t,
                                                   const Eigen::Vector3d& centre, const Eigen::Vector3d& up_object,
                                                   const Eigen::Vector3d& axis, int count);

}  // namespace vkpose
