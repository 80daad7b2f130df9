// Back-projection of the chosen pixels exactly as the official Dataset.dpt_2_pcld computes it (swin_de_pose/datasets/linemod/linemod_dataset.py):
//   z = float32(depth_raw / raw_per_m)          (float32 division, as numpy on the float32 depth)
//   x = float32(((u − cx) · z) / fx),  y = float32(((v − cy) · z) / fy)   in float64, then cast
//   (x, y, z) = 0 where z <= 1e-8; a coordinate whose float64 value is not finite is 0.
// It runs on the host: the float64 arithmetic the checkpoint was trained with is not available
// on most embedded GPUs (no shaderFloat64), and it is 2 N double operations per frame.
#pragma once
#include <cstdint>
#include <vector>

namespace vkpose {

struct PinholeCamera {
  double fx, fy, cx, cy;
};

// filled: [height * width] raw depth units (fill_depth); choose: pixel indices row * width + col,
// each in range. Writes [choose.size() * 3] float32 x, y, z in metres to `xyz` (resized; a buffer
// kept across frames is reused).
void back_project(const std::vector<float>& filled, int width, const PinholeCamera& camera, double raw_per_m,
                  const std::vector<int32_t>& choose, std::vector<float>& xyz);
// The same, returned.
std::vector<float> back_project(const std::vector<float>& filled, int width, const PinholeCamera& camera,
                                double raw_per_m, const std::vector<int32_t>& choose);

}  // namespace vkpose
