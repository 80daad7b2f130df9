// Pinhole camera intrinsics (OpenCV convention: x right, y down, z forward; pixel (u, v) =
// (column, row); X = (u - cx) Z / fx, Y = (v - cy) Z / fy).
#pragma once
#include <string>

namespace vkpose {

struct CameraIntrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  int width = 0, height = 0;  // 0 when the source does not say
};

// `spec` is either "fx,fy,cx,cy" or a JSON file with numbers fx, fy, cx, cy (optional width,
// height) or a BOP "cam_K" (row-major 3x3). Throws naming the file/argument and the key.
CameraIntrinsics parse_camera(const std::string& spec);
// Plausible intrinsics, else an Error "<what>: ..." naming the value and the range: fx, fy in
// [1, 1e5] pixels, cx, cy in [-1e5, 1e5] pixels (the float32 the GPU reads stays exact enough).
void validate_intrinsics(const CameraIntrinsics& c, const std::string& what);

}  // namespace vkpose
