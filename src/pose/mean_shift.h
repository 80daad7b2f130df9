// The blurring mean shift of SwinDePose/FFB6D (official swin_de_pose/utils/meanshift_pytorch.py MeanShiftTorch.fit), exactly:
// every point is a seed and moves; each iteration replaces every point by the Gaussian-weighted
// mean (bandwidth bw, no truncation) of all current points; it stops when the largest move is
// below bw·1e-3 or after max_iter + 1 iterations. The mode is the converged point with the most
// converged points closer than bw (first such point on ties, like torch.max); the inliers are the
// points closer than bw to the mode, measured on the converged positions.
//
// Cost O(iterations·M²); computed in float32 like the reference, with the kernel evaluated once
// per pair (w_ij = w_ji), an inlined vectorised exp (≤ 2 ulp from expf) and 8-lane SIMD.
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace vkpose {

struct MeanShiftOptions {
  float bandwidth = 0.04f;  // metres
  int max_iter = 300;       // the reference's max_iter: at most max_iter + 1 iterations
};

struct MeanShiftResult {
  Eigen::Vector3f mode = Eigen::Vector3f::Zero();
  std::vector<uint8_t> inliers;  // [M], 1 = within bw of the mode
  int mode_index = -1;           // index of the point whose converged position is the mode
  int iterations = 0;
  int inlier_count = 0;
};

// points: M rows of x, y, z (row-major [M,3]). M = 0 gives mode_index = -1 and no inliers.
MeanShiftResult mean_shift(const float* points, int M, const MeanShiftOptions& options = {});
MeanShiftResult mean_shift(const std::vector<Eigen::Vector3f>& points, const MeanShiftOptions& options = {});

}  // namespace vkpose
