// A whole depth frame in metres with its camera: what object proposals, refinement and
// verification read (the network sees its own copy in the model's unit).
#pragma once
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "src/io/camera.h"

namespace vkpose {

struct MetricDepth {
  int width = 0, height = 0;
  std::vector<float> z;  // row-major [height, width], metres; 0 = no measurement
  CameraIntrinsics camera;

  float at(int u, int v) const { return z[size_t(v) * size_t(width) + size_t(u)]; }
  // The camera-frame point of pixel (u, v) at depth `depth` (OpenCV pinhole, pixel centres at integers).
  Eigen::Vector3f point(int u, int v, float depth) const {
    return {float((u - camera.cx) * depth / camera.fx), float((v - camera.cy) * depth / camera.fy), depth};
  }
  // Pixel (column, row) of a camera-frame point with z > 0, not rounded.
  Eigen::Vector2d project(const Eigen::Vector3d& p) const {
    return {camera.fx * p.x() / p.z() + camera.cx, camera.fy * p.y() / p.z() + camera.cy};
  }
};

// uint16 depth with `metres_per_unit` -> metres (0 stays 0), into `out` (its buffer reused).
void to_metric_depth(const std::vector<uint16_t>& depth, int width, int height, double metres_per_unit,
                     const CameraIntrinsics& camera, MetricDepth& out);
inline MetricDepth metric_depth(const std::vector<uint16_t>& depth, int width, int height, double metres_per_unit,
                                const CameraIntrinsics& camera) {
  MetricDepth m;
  to_metric_depth(depth, width, height, metres_per_unit, camera, m);
  return m;
}

}  // namespace vkpose
