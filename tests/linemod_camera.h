// The LineMod / LM-O Kinect (weights_converter/reference/config.py LINEMOD_K), the camera of the
// tests' rendered whole frames.
#pragma once
#include "src/io/camera.h"

namespace vkpose {

inline CameraIntrinsics linemod_camera(int width = 640, int height = 480) {
  CameraIntrinsics c;
  c.fx = 572.4114, c.fy = 573.57043, c.cx = 325.2611, c.cy = 242.04899, c.width = width, c.height = height;
  return c;
}

}  // namespace vkpose
