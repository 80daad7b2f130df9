// Hole filling of the raw depth image: ip_basic `fill_in_multiscale` as SwinDePose calls it
// (official swin_de_pose/utils/ip_basic/ip_basic/depth_map_utils_ycb.py fill_in_multiscale, through swin_de_pose/utils/basic_utils.py Basic_Utils.fill_missing), on the CPU with OpenCV — the same library and calls as the reference's
// python3-opencv, so the result is bit-identical on this machine.
#pragma once
#include <cstdint>
#include <vector>

#include "core/model_config.h"

namespace vkpose {

// fill_in_multiscale(depth_m, max_depth, extrapolate=False, blur_type='bilateral'): float32
// metres in and out, row-major h x w. Pixels above the first valid pixel of a column stay 0;
// depths beyond max_depth come back negative (the official inversion is not undone there).
std::vector<float> fill_in_multiscale(const std::vector<float>& depth_m, int h, int w, float max_depth);

// Basic_Utils.fill_missing plus the dataset's cast (official swin_de_pose/utils/basic_utils.py; the uint16 cast in linemod/linemod_dataset.py and ycb/ycb_dataset.py Dataset.get_item), raw uint16 depth in the
// dataset's unit (linemod: mm, ycb: 0.1 mm, i.e. 1 / config.depth_to_m per metre) in, the filled
// depth in the same unit out, as float:
//   linemod: the uint16-truncated values (what normals, xyz and the valid mask use);
//   ycb:     the float result (xyz and the mask use it; normals use uint16(value / 10)).
// Throws when raw.size() != h * w or the dataset is unknown.
std::vector<float> fill_depth(const std::vector<uint16_t>& raw, int h, int w, const ModelConfig& config);

}  // namespace vkpose
