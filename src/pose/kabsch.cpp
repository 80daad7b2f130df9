#include "src/pose/kabsch.h"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <string>

#include "core/error.h"

namespace vkpose {

RigidTransform fit_rigid_transform(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b) {
  if (a.size() != b.size() || a.size() < 3)
    throw Error("fit_rigid_transform: needs two sets of ≥ 3 corresponding points, got " + std::to_string(a.size()) +
                " and " + std::to_string(b.size()));
  Eigen::Vector3d ca = Eigen::Vector3d::Zero(), cb = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < a.size(); ++i) ca += a[i], cb += b[i];
  ca /= double(a.size());
  cb /= double(b.size());
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < a.size(); ++i) H += (a[i] - ca) * (b[i] - cb).transpose();
  // numpy: H = U S Vt, R = Vtᵀ Uᵀ = V Uᵀ; on a reflection the last row of Vt (column of V) flips.
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d V = svd.matrixV();
  const Eigen::Matrix3d U = svd.matrixU();
  Eigen::Matrix3d R = V * U.transpose();
  if (R.determinant() < 0) {
    V.col(2) *= -1;
    R = V * U.transpose();
  }
  RigidTransform T;
  T.R = R;
  T.t = cb - R * ca;
  return T;
}

}  // namespace vkpose
