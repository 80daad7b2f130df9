// Plain scalar reference of the blurring mean shift (official swin_de_pose/utils/meanshift_pytorch.py MeanShiftTorch.fit), written straight from the
// formulas in double precision: no symmetry, no vectorisation, std::exp.
#pragma once
#include <Eigen/Core>
#include <vector>

namespace vkpose::test {

struct ReferenceMeanShift {
  Eigen::Vector3d mode;
  std::vector<bool> inliers;
  int iterations = 0;
};

ReferenceMeanShift reference_mean_shift(const std::vector<Eigen::Vector3f>& points, double bw, int max_iter);

}  // namespace vkpose::test
